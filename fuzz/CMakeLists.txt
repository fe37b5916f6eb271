# libFuzzer target for the corner-file parser (clang only):
#   cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz
#   build-fuzz/corner_parser_fuzzer fuzz/corpus/corner_parser -max_total_time=60
# scripts/fuzz.sh does all of it. The parser sources are compiled in directly, with
# AddressSanitizer and UndefinedBehaviorSanitizer, so that the fuzzer sees every edge.
cmake_minimum_required(VERSION 3.16)
project(camcalib_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzzers need clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
set(CAMCALIB_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/..)
add_executable(corner_parser_fuzzer
  corner_parser_fuzzer.cc
  ${CAMCALIB_ROOT}/src/io/corner_io.cc
  ${CAMCALIB_ROOT}/src/io/file_util.cc)
target_include_directories(corner_parser_fuzzer PRIVATE ${CAMCALIB_ROOT}/include
                           ${CAMCALIB_ROOT}/src/io)
target_link_libraries(corner_parser_fuzzer PRIVATE Eigen3::Eigen)
target_compile_options(corner_parser_fuzzer PRIVATE -g -O1 -fno-omit-frame-pointer
  -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
target_link_options(corner_parser_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)

# The image reader (issue 12): header checks and the JPEG / PNG decoders on arbitrary
# bytes. OpenCV's own decoders (BMP, TIFF, WebP, ...) are reached through dlopen, as in
# camcalib, and are not instrumented.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
find_package(JPEG REQUIRED)
find_package(PNG REQUIRED)
add_executable(image_reader_fuzzer
  image_reader_fuzzer.cc
  ${CAMCALIB_ROOT}/src/io/image_read.cc
  ${CAMCALIB_ROOT}/src/io/image_codecs.cc
  ${CAMCALIB_ROOT}/src/io/file_util.cc
  ${CAMCALIB_ROOT}/src/io/corner_io.cc)
target_include_directories(image_reader_fuzzer PRIVATE ${CAMCALIB_ROOT}/include
                           ${CAMCALIB_ROOT}/src/io)
target_link_libraries(image_reader_fuzzer PRIVATE Eigen3::Eigen opencv_core JPEG::JPEG PNG::PNG ${CMAKE_DL_LIBS})
target_compile_options(image_reader_fuzzer PRIVATE -g -O1 -fno-omit-frame-pointer
  -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
target_link_options(image_reader_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
