#!/usr/bin/env bash
# Builds the library, the app and the whole test suite with AddressSanitizer and
# UndefinedBehaviorSanitizer (build-asan/) and runs the suite; any report fails it.
set -euo pipefail
cd "$(dirname "$0")/.."
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
BUILD_DIR=build-asan bash scripts/build.sh -DCAMCALIB_SANITIZE=ON -DCAMCALIB_BUILD_BENCH=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo
ctest --test-dir build-asan --output-on-failure -j"$(nproc)"
