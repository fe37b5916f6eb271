# A standalone project, as a SLAM system would write it: it finds the installed camcalib
# package (or a build tree, with -Dcamcalib_DIR=<build dir>) and nothing of its sources.
#
#   cmake -S examples/slam_camera -B /tmp/slam -DCMAKE_PREFIX_PATH=<camcalib prefix>
#   cmake --build /tmp/slam && /tmp/slam/slam_camera camera.json camera.yaml
cmake_minimum_required(VERSION 3.16)
project(slam_camera LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

# `io` for read_calibration(); the camera itself is in the core.
find_package(camcalib 0.1 REQUIRED COMPONENTS core io)

add_executable(slam_camera main.cc)
target_link_libraries(slam_camera PRIVATE camcalib::camcalib camcalib::io)
