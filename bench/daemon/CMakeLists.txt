# spancald latency: confirming input -> placement verdict through the real service path.
add_executable(bench_daemon_latency bench_daemon_latency.cpp)
target_link_libraries(bench_daemon_latency PRIVATE spancald_demo spancal_warnings)
target_include_directories(bench_daemon_latency PRIVATE ${PROJECT_SOURCE_DIR}/tests)
