# Detection benchmarks: bench_detect (Google Benchmark: ours vs cv::findCirclesGrid + solvePnP)
# and bench_detect_accuracy (centre-estimator study, a printed table).
add_executable(bench_detect_accuracy detect_accuracy.cpp)
target_link_libraries(bench_detect_accuracy PRIVATE spancal_calib spancal_warnings)
add_executable(bench_detect bench_detect.cpp)
target_link_libraries(bench_detect PRIVATE spancal_calib spancal_warnings benchmark::benchmark)
