#!/usr/bin/env bash
# Installs the Debian 12 packages camcalib needs (run as root; idempotent; quick when
# everything is already present). Also unpacks OpenCV's sample images (package
# opencv-doc) into third_party/opencv-samples for the tests that use them.
set -euo pipefail

PACKAGES=(
  cmake g++ make pkg-config
  libeigen3-dev libceres-dev libopencv-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev libjpeg-dev libpng-dev libopencv-contrib-dev
  python3-mrcal python3-numpy
  # mrgingham: a chessboard detector measured beside camcalib's by bench/detect_bench
  # --mrgingham (bench/README.md); no test needs it.
  mrgingham
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "install_deps.sh: missing packages (${missing[*]}); run as root" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# --- OpenCV's sample images (left01.jpg .. left14.jpg, right01.jpg .. right14.jpg;
# upstream has no left10.jpg / right10.jpg) and the stereo sample's list of pairs ---
# Taken from Debian's opencv-doc package, which is downloaded and unpacked in a temporary
# directory rather than installed: it is ~100 MB of HTML, and Docker-style images often
# exclude /usr/share/doc from dpkg, so an installed copy might not even hold the files.
repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
samples_dir="$repo_root/third_party/opencv-samples"
sample_names=(left01 left02 left03 left04 left05 left06 left07 left08 left09
              left11 left12 left13 left14)
# The stereo sample's right camera, in a directory of its own: opencv-samples/ is the
# left camera's image directory for the tests that calibrate from it.
stereo_dir="$repo_root/third_party/opencv-stereo"
right_names=(right01 right02 right03 right04 right05 right06 right07 right08 right09
             right11 right12 right13 right14)

samples_present() {
  local n
  for n in "${sample_names[@]}"; do
    [ -s "$samples_dir/$n.jpg" ] || return 1
  done
  for n in "${right_names[@]}"; do
    [ -s "$stereo_dir/$n.jpg" ] || return 1
  done
  [ -s "$stereo_dir/stereo_calib.xml" ] || return 1
}

if ! samples_present; then
  tmp="$(mktemp -d)"
  trap 'rm -rf "$tmp"' EXIT
  # apt drops privileges to _apt for downloads; let it write into the temp directory.
  chmod 0777 "$tmp"
  if ! (cd "$tmp" && apt-get download -qq opencv-doc >/dev/null 2>&1); then
    # Fresh containers ship without package lists.
    if [ "$(id -u)" -eq 0 ]; then apt-get update -qq; fi
    (cd "$tmp" && apt-get download -qq opencv-doc)
  fi
  deb="$(ls "$tmp"/opencv-doc_*.deb)"
  # Unpack only the sample data (a few seconds instead of the whole package); the images
  # may be shipped gzip'd depending on the package version, hence the trailing '*'.
  mkdir -p "$tmp/root"
  dpkg-deb --fsys-tarfile "$deb" |
    tar -x -C "$tmp/root" --wildcards \
      './usr/share/doc/opencv-doc/examples/data/left[0-9][0-9].jpg*' \
      './usr/share/doc/opencv-doc/examples/data/left_intrinsics.yml*' \
      './usr/share/doc/opencv-doc/examples/data/right[0-9][0-9].jpg*' \
      './usr/share/doc/opencv-doc/examples/data/stereo_calib.xml*'
  data="$tmp/root/usr/share/doc/opencv-doc/examples/data"
  mkdir -p "$samples_dir" "$stereo_dir"
  for f in "$data"/*; do
    case "$(basename "$f")" in
      right*|stereo_calib*) dest="$stereo_dir" ;;
      *) dest="$samples_dir" ;;
    esac
    case "$f" in
      *.gz) gzip -dc "$f" > "$dest/$(basename "${f%.gz}")" ;;
      *) cp "$f" "$dest/" ;;
    esac
  done
  if ! samples_present; then
    echo "install_deps.sh: opencv-doc did not provide ${sample_names[*]} (.jpg)" >&2
    exit 1
  fi
  echo "install_deps.sh: OpenCV sample images in $samples_dir and $stereo_dir"
fi
