# Accuracy of method R from rendered images to extrinsics (docs/accuracy.md).
add_executable(study_rod_rendered study_rod_rendered.cpp)
target_link_libraries(study_rod_rendered PRIVATE spancal_calib spancal_warnings)
