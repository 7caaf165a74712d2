# spancald latency: confirming input -> placement verdict through the real service path.
add_executable(bench_daemon_latency bench_daemon_latency.cpp)
target_link_libraries(bench_daemon_latency PRIVATE spancald_demo spancal_warnings)
target_include_directories(bench_daemon_latency PRIVATE ${PROJECT_SOURCE_DIR}/tests)
# spancald: the last confirming input of a session -> its committed revision, detections handed
# to the solve vs detected again (issue 20).
add_executable(bench_commit_latency bench_commit_latency.cpp)
target_link_libraries(bench_commit_latency PRIVATE spancald_demo spancal_warnings)
target_include_directories(bench_commit_latency PRIVATE ${PROJECT_SOURCE_DIR}/tests)
