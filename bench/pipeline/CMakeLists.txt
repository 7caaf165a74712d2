# Accuracy of method R from rendered images to extrinsics (docs/accuracy.md).
add_executable(study_rod_rendered study_rod_rendered.cpp)
target_link_libraries(study_rod_rendered PRIVATE spancal_bench_support spancal_warnings)

# Solve time and memory against cameras and placements (docs/performance.md).
add_executable(bench_solve_scaling bench_solve_scaling.cpp)
target_link_libraries(bench_solve_scaling PRIVATE spancal_calib spancal_warnings)

# Method R with inputs drawn from their stated tolerances (docs/accuracy.md, issue 12).
add_executable(study_rod_tolerances study_rod_tolerances.cpp)
target_link_libraries(study_rod_tolerances PRIVATE spancal_bench_support spancal_warnings)

# Which attitudes make the intrinsics observable (docs/accuracy.md, issue 12 step 5).
add_executable(study_rod_observability study_rod_observability.cpp)
target_link_libraries(study_rod_observability PRIVATE spancal_bench_support spancal_warnings)

# The model-fit gate's diagnosis of input mistakes on rigs unlike the default (docs/accuracy.md,
# issue 24).
add_executable(study_rod_mistakes study_rod_mistakes.cpp)
target_link_libraries(study_rod_mistakes PRIVATE spancal_bench_support spancal_warnings)

# Method R with free views of the plate per camera (docs/accuracy.md, issue 24).
add_executable(study_rod_free_views study_rod_free_views.cpp)
target_link_libraries(study_rod_free_views PRIVATE spancal_bench_support spancal_warnings)

# The model-fit gate's diagnosis for method L (docs/accuracy.md, issue 24).
add_executable(study_line_mistakes study_line_mistakes.cpp)
target_link_libraries(study_line_mistakes PRIVATE spancal_bench_support spancal_warnings)
