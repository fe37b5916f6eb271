#!/usr/bin/env bash
# Builds the libFuzzer targets, the corner-file parser and the image reader, with clang
# (ASan + UBSan) and fuzzes each for a bounded time, starting from the committed seed corpus (fixed -seed, so a
# run is reproducible up to how many inputs the time allows).
#   scripts/fuzz.sh [SECONDS]   (default 60)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
bash scripts/install_deps.sh
need=()
for p in clang libclang-rt-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done
if [ "${#need[@]}" -gt 0 ]; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}"
fi
cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo > /dev/null
cmake --build build-fuzz -j"$(nproc)"
# A scratch copy of the corpus: what the fuzzer adds is not committed.
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cp fuzz/corpus/corner_parser/* "$work/"
build-fuzz/corner_parser_fuzzer "$work" -seed=1 -max_total_time="$seconds" -max_len=8192 \
  -timeout=5 -rss_limit_mb=2048 -print_final_stats=1 2>&1 | tail -n 15
# The image reader (header checks, libjpeg and libpng decoding), from small images.
mkdir -p "$work/images"
cp fuzz/corpus/image_reader/* "$work/images/"
build-fuzz/image_reader_fuzzer "$work/images" -seed=1 -max_total_time="$seconds" -max_len=65536 \
  -timeout=5 -rss_limit_mb=2048 -print_final_stats=1 2>&1 | tail -n 15
