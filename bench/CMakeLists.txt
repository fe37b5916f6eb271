# calib_bench: camcalib::calibrate against cv::calibrateCamera on identical synthetic
# observations, one forked child per measurement (bench/README.md). Not a test.
add_executable(calib_bench calib_bench.cc)
target_link_libraries(calib_bench PRIVATE camcalib::camcalib ${OpenCV_LIBS})
# tests/support/synthetic.h: the scenes the tests use.
target_include_directories(calib_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_options(calib_bench PRIVATE ${CAMCALIB_WARNINGS})
