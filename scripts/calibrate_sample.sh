#!/usr/bin/env bash
# Quick start, the main job: installs what is missing, builds, and calibrates the bundled
# corners of OpenCV's left*.jpg sample (data/left: 9 x 6 corners, 25 mm squares).
set -euo pipefail
cd "$(dirname "$0")/.."
# Builds only what it runs, calib_app and the library (about three minutes on two idle
# cores once the packages are installed, more on a busy machine; the whole suite is
# scripts/test.sh's, in the same build directory).
BUILD_TARGETS=calib_app bash scripts/build.sh
mkdir -p out
"${BUILD_DIR:-build}/apps/calib_app" --corners data/left --square 25 --image-size 640x480 \
  --output out/left.json "$@"
echo "wrote out/left.json"
