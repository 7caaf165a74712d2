# The rig check on rendered sessions: false-alarm rate and smallest movement detected
# (docs/accuracy.md, "Has the rig moved?").
add_executable(study_check study_check.cpp refined_mode.cpp)
target_link_libraries(study_check PRIVATE spancal_bench_support spancal_warnings)
add_executable(study_check_line study_check_line.cpp)
target_link_libraries(study_check_line PRIVATE spancal_bench_support spancal_warnings)
