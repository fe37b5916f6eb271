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
camcalib_add_test(se3_test SOURCES se3_test.cc)
camcalib_add_test(refine_test SOURCES refine_test.cc)
camcalib_add_test(homography_test SOURCES homography_test.cc)
camcalib_add_test(zhang_test SOURCES zhang_test.cc)
camcalib_add_test(calibrate_test SOURCES calibrate_test.cc)
camcalib_add_test(statistics_test SOURCES statistics_test.cc)

# --- OpenCV agreement and everything OpenCV-facing ---
if(CAMCALIB_BUILD_IO)
  camcalib_add_test(opencv_agreement_test SOURCES opencv_agreement_test.cc LIBS ${OpenCV_LIBS})
  camcalib_add_test(detect_test SOURCES detect_test.cc LIBS camcalib::io ${OpenCV_LIBS})
endif()
