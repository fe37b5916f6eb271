# Installation and package export: `find_package(camcalib REQUIRED)` then link
# camcalib::camcalib (core: Eigen + Ceres) and, if built, camcalib::io (OpenCV side).
include(CMakePackageConfigHelpers)

set(CAMCALIB_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/camcalib)

install(DIRECTORY include/camcalib DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        PATTERN "*.in" EXCLUDE)
install(FILES ${PROJECT_BINARY_DIR}/include/camcalib/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/camcalib)

set(CAMCALIB_EXPORTED_TARGETS camcalib)
if(TARGET camcalib_io)
  list(APPEND CAMCALIB_EXPORTED_TARGETS camcalib_io)
  set(CAMCALIB_HAS_IO TRUE)
else()
  set(CAMCALIB_HAS_IO FALSE)
endif()

install(TARGETS ${CAMCALIB_EXPORTED_TARGETS}
        EXPORT camcalibTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
if(TARGET calib_app)
  install(TARGETS calib_app RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

install(EXPORT camcalibTargets NAMESPACE camcalib:: DESTINATION ${CAMCALIB_CMAKE_DIR})
# The build tree is usable without installing: point camcalib_DIR at the build folder.
export(EXPORT camcalibTargets NAMESPACE camcalib::
       FILE ${PROJECT_BINARY_DIR}/camcalibTargets.cmake)

configure_package_config_file(cmake/camcalibConfig.cmake.in
  ${PROJECT_BINARY_DIR}/camcalibConfig.cmake
  INSTALL_DESTINATION ${CAMCALIB_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/camcalibConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/camcalibConfig.cmake
              ${PROJECT_BINARY_DIR}/camcalibConfigVersion.cmake
        DESTINATION ${CAMCALIB_CMAKE_DIR})
