# calib_app: flags -> camcalib::io / camcalib::calibrate calls -> summary and files.
add_executable(calib_app calib_app.cc image_files.cc rig_command.cc)
target_link_libraries(calib_app PRIVATE camcalib::io CLI11::CLI11)
target_compile_options(calib_app PRIVATE ${CAMCALIB_WARNINGS})
# Where `cmake --install` puts docs/*.md (cmake/camcalibInstall.cmake), for --help: the
# installed calib_app finds them relative to itself (the prefix may differ at install
# time), and names the configured place otherwise.
include(GNUInstallDirs)
if(IS_ABSOLUTE "${CMAKE_INSTALL_DOCDIR}")
  set(_camcalib_doc_from_bin "")
else()
  file(RELATIVE_PATH _camcalib_doc_from_bin
       ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR} ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DOCDIR})
endif()
target_compile_definitions(calib_app PRIVATE
  CAMCALIB_DOC_FROM_BIN="${_camcalib_doc_from_bin}"
  CAMCALIB_INSTALL_DOCDIR="${CMAKE_INSTALL_FULL_DOCDIR}")

# extract_corners: images -> grid corner files (how data/left was made, data/README.md).
add_executable(extract_corners extract_corners.cc)
target_link_libraries(extract_corners PRIVATE camcalib::io CLI11::CLI11)
target_compile_options(extract_corners PRIVATE ${CAMCALIB_WARNINGS})
