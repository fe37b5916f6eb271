# calib_bench: camcalib::calibrate against cv::calibrateCamera on identical synthetic
# observations, one forked child per measurement (bench/README.md). Not a test.
add_executable(calib_bench calib_bench.cc)
target_link_libraries(calib_bench PRIVATE camcalib::camcalib ${OpenCV_LIBS})
# tests/support/synthetic.h: the scenes the tests use.
target_include_directories(calib_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_options(calib_bench PRIVATE ${CAMCALIB_WARNINGS})

# init_study: the wide-angle initialisation on 100 random cameras per wide model
# (docs/method.md, bench/README.md). Not a test.
add_executable(init_study init_study.cc)
target_link_libraries(init_study PRIVATE camcalib::camcalib)
target_include_directories(init_study PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_options(init_study PRIVATE ${CAMCALIB_WARNINGS})

# input_bench: calib_app's time on every hostile input (tests/support/hostile_cases.h) and
# the corner-file parser on 10,000 files (bench/README.md). Not a test.
if(TARGET calib_app)
  add_executable(input_bench input_bench.cc)
  target_link_libraries(input_bench PRIVATE camcalib::io)
  target_include_directories(input_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_options(input_bench PRIVATE ${CAMCALIB_WARNINGS})
  target_compile_definitions(input_bench PRIVATE
    CAMCALIB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CALIB_APP_PATH="$<TARGET_FILE:calib_app>")
  add_dependencies(input_bench calib_app)
endif()

# model_bench: one projection with Jacobians per model, one camera and two alternating
# (bench/README.md). Not a test.
add_executable(model_bench model_bench.cc)
target_link_libraries(model_bench PRIVATE camcalib::camcalib)
target_compile_options(model_bench PRIVATE ${CAMCALIB_WARNINGS})

# mc_study: standard deviations against a Monte Carlo spread, per model (bench/README.md).
# Not a test.
add_executable(mc_study mc_study.cc)
target_link_libraries(mc_study PRIVATE camcalib::camcalib)
target_include_directories(mc_study PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_options(mc_study PRIVATE ${CAMCALIB_WARNINGS})

# detect_bench: the chessboard detectors on rendered images with known corners, per
# resolution: time per image, RMS error and bias of the corners (bench/README.md).
if(CAMCALIB_BUILD_IO)
  add_executable(detect_bench detect_bench.cc)
  target_link_libraries(detect_bench PRIVATE camcalib::io ${OpenCV_LIBS})
  target_include_directories(detect_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_options(detect_bench PRIVATE ${CAMCALIB_WARNINGS})
endif()
