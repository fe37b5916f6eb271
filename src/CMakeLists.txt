# camcalib::camcalib, the core: camera model, SE(3), Zhang's initialisation and the Ceres
# refinement. Eigen and Ceres only: no OpenCV, no file I/O, no printing.
configure_file(${PROJECT_SOURCE_DIR}/include/camcalib/version.h.in
               ${PROJECT_BINARY_DIR}/include/camcalib/version.h @ONLY)

add_library(camcalib
  camera.cc
  se3.cc
  homography.cc
  zhang.cc
  extrinsics.cc
  distortion_init.cc
  calibrate.cc
  uncertainty.cc
  compare.cc
  model_selection.cc
  rig.cc
  models/double_sphere.cc
  models/eucm.cc
  models/kb4.cc
  models/models.cc
  models/opencv8.cc
  models/pinhole_radtan.cc
  pipeline/cost.cc
  pipeline/covariance.cc
  pipeline/diagnostics.cc
  pipeline/initialise.cc
  pipeline/joint.cc
  pipeline/outliers.cc
  pipeline/problem.cc
  pipeline/rig_cost.cc
  pipeline/views.cc
)
add_library(camcalib::camcalib ALIAS camcalib)
target_include_directories(camcalib PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The pipeline's internal headers (src/pipeline/) are found from the sources and the tests,
# never installed.
target_include_directories(camcalib PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(camcalib PUBLIC Eigen3::Eigen Ceres::ceres PRIVATE Threads::Threads)
target_compile_options(camcalib PRIVATE ${CAMCALIB_WARNINGS})
set_target_properties(camcalib PROPERTIES EXPORT_NAME camcalib VERSION ${PROJECT_VERSION}
                      SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
