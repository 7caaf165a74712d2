# Method R: accuracy study (a program that prints a Markdown table) and Google Benchmark.
add_executable(study_rod study_rod.cpp)
target_link_libraries(study_rod PRIVATE spancal_bench_support spancal_warnings)

add_executable(bench_rod bench_rod.cpp)
target_link_libraries(bench_rod PRIVATE spancal_calib benchmark::benchmark spancal_warnings)
