find_package(GTest REQUIRED)
include(GoogleTest)

# camcalib_add_test(NAME SOURCES... [LIBS libs...]): one GoogleTest binary under ctest.
function(camcalib_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE camcalib::camcalib ${ARG_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${CAMCALIB_WARNINGS})
  target_compile_definitions(${name} PRIVATE
    CAMCALIB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CAMCALIB_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

# --- core (camcalib::camcalib) ---
camcalib_add_test(camera_test SOURCES camera_test.cc)
# One test per lens model (tests/models/), the OpenCV comparisons apart.
foreach(_model kb4 opencv8 double_sphere eucm)
  camcalib_add_test(${_model}_test SOURCES models/${_model}_test.cc)
endforeach()
camcalib_add_test(se3_test SOURCES se3_test.cc)
camcalib_add_test(cost_test SOURCES cost_test.cc)
target_include_directories(cost_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
camcalib_add_test(homography_test SOURCES homography_test.cc)
camcalib_add_test(zhang_test SOURCES zhang_test.cc)
# Zhang's steps are internal headers under src/ (not installed).
target_include_directories(homography_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_include_directories(zhang_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
camcalib_add_test(calibrate_test SOURCES calibrate_test.cc)
camcalib_add_test(statistics_test SOURCES statistics_test.cc)
camcalib_add_test(rig_test SOURCES rig_test.cc)
target_include_directories(rig_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
camcalib_add_test(outliers_test SOURCES outliers_test.cc)
target_include_directories(outliers_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
camcalib_add_test(refinement_test SOURCES refinement_test.cc)
# The joint problem of one camera and of a rig (src/pipeline/joint.h).
camcalib_add_test(joint_test SOURCES joint_test.cc)
target_include_directories(joint_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_include_directories(refinement_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
camcalib_add_test(wide_calibration_test SOURCES wide_calibration_test.cc)
camcalib_add_test(initialise_test SOURCES initialise_test.cc)
camcalib_add_test(diagnostics_test SOURCES diagnostics_test.cc)
target_include_directories(diagnostics_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_include_directories(initialise_test PRIVATE ${PROJECT_SOURCE_DIR}/src)

# --- OpenCV agreement and everything OpenCV-facing ---
if(CAMCALIB_BUILD_IO)
  camcalib_add_test(models_opencv_test SOURCES models/models_opencv_test.cc LIBS ${OpenCV_LIBS})
  camcalib_add_test(opencv_agreement_test SOURCES opencv_agreement_test.cc LIBS ${OpenCV_LIBS})
  # calibrate_rig() against cv::stereoCalibrate on OpenCV's stereo sample (data/left, data/right).
  camcalib_add_test(rig_opencv_test SOURCES rig_opencv_test.cc LIBS camcalib::io ${OpenCV_LIBS})
  # The report's axis ticks are an internal of src/io (rig_report_detail.h).
  target_include_directories(rig_opencv_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
  camcalib_add_test(detect_test SOURCES detect_test.cc LIBS camcalib::io ${OpenCV_LIBS})
  # Rendered images with known truth (support/render.h): the renderer, and calibration
  # from detection to parameters for every model.
  camcalib_add_test(render_test SOURCES render_test.cc LIBS camcalib::io ${OpenCV_LIBS})
  camcalib_add_test(render_calibration_test SOURCES render_calibration_test.cc
                    LIBS camcalib::io ${OpenCV_LIBS})
  camcalib_add_test(undistort_test SOURCES undistort_test.cc LIBS camcalib::io ${OpenCV_LIBS})
  camcalib_add_test(report_test SOURCES report_test.cc
                    LIBS camcalib::io nlohmann_json::nlohmann_json ${OpenCV_LIBS})
  target_include_directories(report_test PRIVATE ${PROJECT_SOURCE_DIR}/src/io)
  # camcalib::io's parsers and writers; calib_app run as a program.
  camcalib_add_test(corner_io_test SOURCES corner_io_test.cc LIBS camcalib::io)
  camcalib_add_test(result_io_test SOURCES result_io_test.cc
                    LIBS camcalib::io nlohmann_json::nlohmann_json)
  # Projection uncertainty against mrcal 2.2 (python3-mrcal) and a Monte Carlo.
  camcalib_add_test(uncertainty_test SOURCES uncertainty_test.cc
                    LIBS nlohmann_json::nlohmann_json)
  # compare_cameras() against mrcal's projection_diff.
  camcalib_add_test(compare_test SOURCES compare_test.cc
                    LIBS camcalib::io nlohmann_json::nlohmann_json)
  # --model auto: k-fold cross-validation over whole views.
  camcalib_add_test(model_selection_test SOURCES model_selection_test.cc LIBS camcalib::io)
  if(TARGET calib_app)
    camcalib_add_test(calib_app_test SOURCES calib_app_test.cc
                      LIBS camcalib::io nlohmann_json::nlohmann_json ${OpenCV_LIBS})
    target_compile_definitions(calib_app_test PRIVATE CALIB_APP_PATH="$<TARGET_FILE:calib_app>"
      # For the test that installs the docs (cmake --install --component docs).
      CAMCALIB_CMAKE_COMMAND="${CMAKE_COMMAND}"
      CAMCALIB_INSTALL_BINDIR="${CMAKE_INSTALL_BINDIR}"
      CAMCALIB_INSTALL_DOCDIR="${CMAKE_INSTALL_DOCDIR}"
      CAMCALIB_INSTALL_FULL_DOCDIR="${CMAKE_INSTALL_FULL_DOCDIR}")
    add_dependencies(calib_app_test calib_app)
    # calib_app rig: the stereo sample's files, and every bad input.
    camcalib_add_test(rig_app_test SOURCES rig_app_test.cc
                      LIBS camcalib::io nlohmann_json::nlohmann_json ${OpenCV_LIBS})
    target_compile_definitions(rig_app_test PRIVATE CALIB_APP_PATH="$<TARGET_FILE:calib_app>")
    add_dependencies(rig_app_test calib_app)
    # Issue 5's hostile-input list, run on calib_app; and calibrate() on the same views.
    camcalib_add_test(hostile_input_test SOURCES hostile_input_test.cc
                      LIBS camcalib::io ${OpenCV_LIBS})
    target_compile_definitions(hostile_input_test PRIVATE CALIB_APP_PATH="$<TARGET_FILE:calib_app>")
    add_dependencies(hostile_input_test calib_app)
    # Issue 12's hostile images (pixel bombs, truncated files, FIFOs, ...) on calib_app.
    camcalib_add_test(hostile_image_test SOURCES hostile_image_test.cc
                      LIBS camcalib::io nlohmann_json::nlohmann_json ${OpenCV_LIBS})
    target_compile_definitions(hostile_image_test PRIVATE CALIB_APP_PATH="$<TARGET_FILE:calib_app>")
    add_dependencies(hostile_image_test calib_app)
    # ChArUco boards (issue 12): partial views, calib_app --target charuco.
    camcalib_add_test(charuco_test SOURCES charuco_test.cc
                      LIBS camcalib::io nlohmann_json::nlohmann_json ${OpenCV_LIBS})
    target_compile_definitions(charuco_test PRIVATE CALIB_APP_PATH="$<TARGET_FILE:calib_app>")
    add_dependencies(charuco_test calib_app)
    # Circle grids (issue 12): detection accuracy and calibration on rendered images,
    # calib_app --target circles / acircles and calib_app board.
    camcalib_add_test(circles_test SOURCES circles_test.cc
                      LIBS camcalib::io nlohmann_json::nlohmann_json ${OpenCV_LIBS})
    target_compile_definitions(circles_test PRIVATE CALIB_APP_PATH="$<TARGET_FILE:calib_app>")
    add_dependencies(circles_test calib_app)
  endif()
endif()

# --- package API (issue 7): Camera's copy / thread / allocation promises; every public
# header compiles on its own ---
camcalib_add_test(camera_api_test SOURCES camera_api_test.cc LIBS Threads::Threads)
include(${CMAKE_CURRENT_SOURCE_DIR}/header_tests.cmake)
target_include_directories(se3_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
