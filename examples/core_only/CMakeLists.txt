# A standalone project that links the camcalib core alone: Eigen and Ceres, no OpenCV.
# The core component never looks for OpenCV, so this configures even with
# -DCMAKE_DISABLE_FIND_PACKAGE_OpenCV=ON (scripts/check_package.sh does that).
#
#   cmake -S examples/core_only -B /tmp/core -DCMAKE_PREFIX_PATH=<camcalib prefix>
#   cmake --build /tmp/core && /tmp/core/core_only
cmake_minimum_required(VERSION 3.16)
project(core_only LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(camcalib 0.1 REQUIRED COMPONENTS core)

add_executable(core_only main.cc)
target_link_libraries(core_only PRIVATE camcalib::camcalib)
