cmake_minimum_required(VERSION 3.16)

# The project's version is set here once; it reaches the code through the generated
# header camcalib/version.h, and the package through camcalibConfigVersion.cmake.
project(camcalib VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CAMCALIB_BUILD_IO "Build the OpenCV-facing library (files, images, report)" ON)
option(CAMCALIB_BUILD_APPS "Build calib_app" ON)
option(CAMCALIB_BUILD_TESTS "Build the test suite" ON)
option(CAMCALIB_BUILD_BENCH "Build the benchmark program" ON)
option(CAMCALIB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

if(CAMCALIB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
  # Under AddressSanitizer Eigen switches to its own aligned allocator (a header before
  # each block), while Debian's Ceres was built with plain malloc: a matrix allocated in
  # libceres and freed here (GradientChecker::ProbeResults) would then be freed wrongly.
  # glibc's and ASan's malloc both align to 16 bytes, which is all Eigen needs here.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

# Warnings for our own targets only (never for consumers of the package).
set(CAMCALIB_WARNINGS -Wall -Wextra)

include(GNUInstallDirs)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(src)
if(CAMCALIB_BUILD_IO)
  find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco features2d)
  find_package(nlohmann_json 3 REQUIRED)
  # libjpeg and libpng, to decode JPEG and PNG images with error handlers of our own
  # (src/io/image_read.cc).
  find_package(JPEG REQUIRED)
  find_package(PNG REQUIRED)
  add_subdirectory(src/io)
endif()
if(CAMCALIB_BUILD_APPS AND CAMCALIB_BUILD_IO)
  find_package(CLI11 REQUIRED)
  add_subdirectory(apps)
endif()
if(CAMCALIB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CAMCALIB_BUILD_BENCH AND CAMCALIB_BUILD_IO AND EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()

include(cmake/camcalibInstall.cmake)
