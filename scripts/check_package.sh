#!/usr/bin/env bash
# Proves that camcalib works as a CMake package, the way a SLAM system uses it:
#
#   1. builds the libraries and calib_app (in BUILD_DIR if given, else a fresh build
#      with tests and bench off), installs them into a temporary prefix, and checks what
#      landed there (headers, libraries, config, version file, targets, docs; no path
#      into the source or build tree);
#   2. checks the version: project() in CMakeLists.txt = camcalibConfigVersion.cmake =
#      `calib_app --version` = "camcalib_version" of the JSON it writes;
#   3. makes a calibration file with the installed calib_app from data/left (JSON and
#      OpenCV YAML; examples/slam_camera/left.* when data/left is missing);
#   4. configures, builds and runs examples/core_only against the install with OpenCV
#      hidden from find_package, and checks that nothing of OpenCV is linked;
#   5. configures, builds and runs examples/slam_camera against the install, then
#      against the build tree (camcalib_DIR=BUILD_DIR).
#
# usage: scripts/check_package.sh [BUILD_DIR]
#   BUILD_DIR       an existing build of this checkout, reused (only the package's targets
#                   are built in it); without it a fresh build goes into a temporary folder
#   CAMCALIB_JOBS   parallel jobs (default: 2)
#   CAMCALIB_SHARED=1  for the fresh build: BUILD_SHARED_LIBS=ON
#   KEEP_WORK=1     keep the temporary folder (printed at the end)
# Exit status 0 when every check passes; the first failing check stops the script.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
jobs=${CAMCALIB_JOBS:-2}
work=$(mktemp -d "${TMPDIR:-/tmp}/camcalib-package.XXXXXX")
if [[ "${KEEP_WORK:-0}" == 1 ]]; then
  trap 'echo "check_package: work folder kept: $work"' EXIT
else
  trap 'rm -rf "$work"' EXIT
fi
prefix=$work/prefix

step() { printf '\n== check_package: %s\n' "$*"; }
fail() { printf 'check_package: FAIL: %s\n' "$*" >&2; exit 1; }
# Runs a command with its output in a log, shown only on failure.
quiet() {
  local log=$work/log.$RANDOM
  if ! "$@" >"$log" 2>&1; then
    cat "$log" >&2
    fail "command failed: $*"
  fi
}

# Consumers must find what we point them at, not a registry entry or /usr/local.
consumer_flags=(-DCMAKE_BUILD_TYPE=Release -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)

# --- 1. build and install -------------------------------------------------------------
if [[ $# -ge 1 && -n "$1" ]]; then
  build=$(cd "$1" && pwd)
  [[ -f $build/CMakeCache.txt ]] || fail "$build is not a configured build folder"
  step "reusing the build in $build"
  quiet cmake "$build"  # pick up changed CMake files
else
  build=$work/build
  step "configuring a fresh build in $build"
  shared=OFF
  [[ "${CAMCALIB_SHARED:-0}" == 1 ]] && shared=ON
  quiet cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DBUILD_SHARED_LIBS=$shared \
    -DCAMCALIB_BUILD_TESTS=OFF -DCAMCALIB_BUILD_BENCH=OFF
fi
grep -q "^CMAKE_HOME_DIRECTORY:INTERNAL=$root\$" "$build/CMakeCache.txt" ||
  fail "$build is not a build of $root"

# Only what `cmake --install` installs, so that a full build folder is not rebuilt whole.
targets=()
available=$(cmake --build "$build" --target help 2>/dev/null || true)
for t in camcalib camcalib_io calib_app extract_corners; do
  grep -Eq "(^|[ .:])$t(\$|[ :])" <<<"$available" && targets+=("$t")
done
[[ ${#targets[@]} -gt 0 ]] || targets=(all)
step "building ${targets[*]} (-j$jobs)"
quiet cmake --build "$build" -j"$jobs" --target "${targets[@]}"

step "installing into $prefix"
quiet cmake --install "$build" --prefix "$prefix"

libdir=$(sed -n 's/^CMAKE_INSTALL_LIBDIR:[A-Z]*=//p' "$build/CMakeCache.txt")
libdir=${libdir:-lib}
cmakedir=$prefix/$libdir/cmake/camcalib
has_io=0
[[ -f $build/camcalibIoTargets.cmake ]] && has_io=1
expect=(include/camcalib/camera.h include/camcalib/calibrate.h include/camcalib/se3.h
        include/camcalib/version.h
        "$libdir/cmake/camcalib/camcalibConfig.cmake"
        "$libdir/cmake/camcalib/camcalibConfigVersion.cmake"
        "$libdir/cmake/camcalib/camcalibTargets.cmake")
docdir=$(sed -n 's/^CMAKE_INSTALL_DOCDIR:[A-Z]*=//p' "$build/CMakeCache.txt")
docdir=${docdir:-share/doc/camcalib}
expect+=("$docdir/calib_app.md" "$docdir/formats.md" "$docdir/method.md" "$docdir/using_the_library.md")
if [[ $has_io == 1 ]]; then
  expect+=(include/camcalib/io/result_io.h include/camcalib/io/corner_io.h
           include/camcalib/io/detect.h include/camcalib/io/io_error.h
           "$libdir/cmake/camcalib/camcalibIoTargets.cmake" bin/calib_app)
fi
for f in "${expect[@]}"; do
  [[ -e $prefix/$f ]] || fail "not installed: $f"
done
for lib in camcalib $([[ $has_io == 1 ]] && echo camcalib_io); do
  compgen -G "$prefix/$libdir/lib$lib.*" >/dev/null || fail "not installed: lib$lib"
done
# Every public header of the source tree is installed.
while IFS= read -r h; do
  [[ -e $prefix/include/$h ]] || fail "header not installed: $h"
done < <(cd "$root/include" && find camcalib -name '*.h' \
           $([[ $has_io == 1 ]] || echo "-not -path camcalib/io/*"))
# Nothing internal is installed: Zhang's steps (src/) stay out of the public headers, and
# every installed header includes only installed camcalib headers.
for internal in homography.h zhang.h extrinsics.h distortion_init.h; do
  [[ -e $prefix/include/camcalib/$internal ]] && fail "internal header installed: camcalib/$internal"
done
while IFS= read -r included; do
  [[ -e $prefix/include/$included ]] || fail "an installed header includes $included, which is not installed"
done < <(grep -rhoE '#include "camcalib/[^"]+"' "$prefix/include/camcalib" | sed 's/#include "\(.*\)"/\1/' | sort -u)
# The installed package is relocatable: no path into this checkout or its build.
if grep -rlF -e "$root" -e "$build" "$cmakedir" "$prefix/include" >/dev/null; then
  grep -rnF -e "$root" -e "$build" "$cmakedir" "$prefix/include" >&2
  fail "the installed package names the source or build tree"
fi
# The core's exported link interface names no OpenCV.
core_links=$(awk '/^set_target_properties\(camcalib::camcalib PROPERTIES/,/^\)/' \
               "$cmakedir/camcalibTargets.cmake" | grep INTERFACE_LINK_LIBRARIES || true)
echo "camcalib::camcalib $core_links"
grep -qi opencv <<<"$core_links" && fail "camcalib::camcalib's link interface names OpenCV"
grep -qi opencv "$cmakedir/camcalibTargets.cmake" && fail "camcalibTargets.cmake names OpenCV"
echo "installed: $(cd "$prefix" && find . -type f | wc -l) files"

# --- 2. one version everywhere ---------------------------------------------------------
step "version"
project_version=$(sed -n 's/^project(camcalib VERSION \([0-9.]*\).*/\1/p' "$root/CMakeLists.txt")
package_version=$(sed -n 's/^set(PACKAGE_VERSION "\(.*\)")/\1/p' "$cmakedir/camcalibConfigVersion.cmake")
header_version=$(sed -n 's/^#define CAMCALIB_VERSION_STRING "\(.*\)"/\1/p' "$prefix/include/camcalib/version.h")
echo "CMakeLists.txt $project_version, package $package_version, version.h $header_version"
[[ -n $project_version && $package_version == "$project_version" &&
   $header_version == "$project_version" ]] || fail "the versions differ"

# --- 3. a calibration file -------------------------------------------------------------
calibrations=()
if [[ $has_io == 1 ]]; then
  app_version=$("$prefix/bin/calib_app" --version)
  echo "calib_app --version: $app_version"
  [[ $app_version == *" $project_version" ]] || fail "calib_app --version is not $project_version"
  # --help names the installed documentation.
  # Captured first: `--help | grep -q` under pipefail fails when grep stops reading before
  # calib_app has written all of its help (SIGPIPE), which depends on timing.
  help_text=$("$prefix/bin/calib_app" --help)
  grep -qF "$(cd "$prefix/$docdir" && pwd -P)/" <<<"$help_text" ||
    fail "calib_app --help does not name $prefix/$docdir"
  if [[ -d $root/data/left ]]; then
    step "calibrating data/left with the installed calib_app"
    for ext in json yaml; do
      quiet "$prefix/bin/calib_app" --corners "$root/data/left" --square 25 \
        --image-size 640x480 --threads 1 --quiet --output "$work/left.$ext"
      calibrations+=("$work/left.$ext")
    done
    json_version=$(sed -n 's/.*"camcalib_version": *"\([^"]*\)".*/\1/p' "$work/left.json" | head -1)
    echo "JSON camcalib_version: $json_version"
    [[ $json_version == "$project_version" ]] || fail "the JSON's camcalib_version is not $project_version"
  else
    echo "no data/left: using the committed examples/slam_camera/left.{json,yaml}"
    calibrations=("$root/examples/slam_camera/left.json" "$root/examples/slam_camera/left.yaml")
  fi
fi

# --- 4. the core alone, without OpenCV -------------------------------------------------
step "examples/core_only against the install, OpenCV hidden"
quiet cmake -S "$root/examples/core_only" -B "$work/core_only" "${consumer_flags[@]}" \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_DISABLE_FIND_PACKAGE_OpenCV=ON
grep -q "^camcalib_DIR:PATH=$cmakedir\$" "$work/core_only/CMakeCache.txt" ||
  fail "core_only did not find the installed package"
grep -q "^OpenCV_DIR" "$work/core_only/CMakeCache.txt" && fail "core_only's configure looked for OpenCV"
quiet cmake --build "$work/core_only" -j"$jobs"
link_line=$(cat "$work/core_only/CMakeFiles/core_only.dir/link.txt")
grep -qi opencv <<<"$link_line" && fail "core_only's link line names OpenCV: $link_line"
if ldd "$work/core_only/core_only" | grep -i opencv; then
  fail "core_only loads OpenCV"
fi
echo "no OpenCV in core_only's link line or its ldd"
"$work/core_only/core_only" || fail "core_only failed"

# --- 5. the SLAM example, against the install and against the build tree ---------------
if [[ $has_io == 1 ]]; then
  step "examples/slam_camera against the install"
  quiet cmake -S "$root/examples/slam_camera" -B "$work/slam_install" "${consumer_flags[@]}" \
    -DCMAKE_PREFIX_PATH="$prefix"
  grep -q "^camcalib_DIR:PATH=$cmakedir\$" "$work/slam_install/CMakeCache.txt" ||
    fail "slam_camera did not find the installed package"
  quiet cmake --build "$work/slam_install" -j"$jobs"
  "$work/slam_install/slam_camera" "${calibrations[@]}" || fail "slam_camera (install) failed"

  step "examples/slam_camera against the build tree"
  quiet cmake -S "$root/examples/slam_camera" -B "$work/slam_build" "${consumer_flags[@]}" \
    -Dcamcalib_DIR="$build"
  quiet cmake --build "$work/slam_build" -j"$jobs"
  "$work/slam_build/slam_camera" "${calibrations[@]}" || fail "slam_camera (build tree) failed"
fi

step "all package checks passed"
