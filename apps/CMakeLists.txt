# calib_app: flags -> camcalib::io / camcalib::calibrate calls -> summary and files.
add_executable(calib_app calib_app.cc)
target_link_libraries(calib_app PRIVATE camcalib::io CLI11::CLI11)
target_compile_options(calib_app PRIVATE ${CAMCALIB_WARNINGS})

# extract_corners: images -> grid corner files (how data/left was made, data/README.md).
add_executable(extract_corners extract_corners.cc)
target_link_libraries(extract_corners PRIVATE camcalib::io CLI11::CLI11)
target_compile_options(extract_corners PRIVATE ${CAMCALIB_WARNINGS})
