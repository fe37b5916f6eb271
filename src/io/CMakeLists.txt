# camcalib::io: everything that touches files and images (corner files, result files,
# chessboard detection), with OpenCV behind it. The core stays free of all of it.
add_library(camcalib_io
  corner_io.cc
  result_io.cc
  rig_io.cc
  rectify.cc
  rig_report.cc
  file_util.cc
  detect.cc
  charuco.cc
  circles.cc
  undistort.cc
  image_codecs.cc
  image_read.cc
  report.cc
  report_uncertainty.cc
  undistort_dir.cc
)
add_library(camcalib::io ALIAS camcalib_io)
target_include_directories(camcalib_io PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# OpenCV is public (detect.h uses cv types). nlohmann-json is header-only and private to
# result_io.cc: BUILD_INTERFACE keeps it out of the exported link interface of the static
# library, so consumers of the package need not find nlohmann_json.
# Not opencv_imgcodecs: it is loaded on first use (image_codecs.h), since linking it makes
# the dynamic loader map ~115 more libraries at every start of calib_app (0.2 s).
target_link_libraries(camcalib_io
  PUBLIC camcalib::camcalib opencv_core opencv_imgproc opencv_calib3d ${CMAKE_DL_LIBS}
  PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> JPEG::JPEG PNG::PNG opencv_aruco
          opencv_features2d)
target_compile_options(camcalib_io PRIVATE ${CAMCALIB_WARNINGS})
set_target_properties(camcalib_io PROPERTIES EXPORT_NAME io VERSION ${PROJECT_VERSION})
