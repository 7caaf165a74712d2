# Method L: accuracy study (a program that prints Markdown) and Google Benchmark.
add_executable(study_line study_line.cpp)
target_link_libraries(study_line PRIVATE spancal_bench_support spancal_warnings)

add_executable(bench_line bench_line.cpp)
target_link_libraries(bench_line PRIVATE spancal_calib benchmark::benchmark spancal_warnings)

add_executable(study_line_rendered study_line_rendered.cpp)
target_link_libraries(study_line_rendered PRIVATE spancal_bench_support spancal_warnings)

# Method L with inputs drawn from their stated tolerances (docs/accuracy.md, issue 12).
add_executable(study_line_tolerances study_line_tolerances.cpp)
target_link_libraries(study_line_tolerances PRIVATE spancal_bench_support spancal_warnings)

# Which bar placements make the intrinsics observable (docs/accuracy.md, issue 12 step 5).
add_executable(study_line_observability study_line_observability.cpp)
target_link_libraries(study_line_observability PRIVATE spancal_bench_support spancal_warnings)
