# Tests of the spancald service (daemon/spancald).
spancal_add_test(test_daemon_config SOURCES test_config.cpp test_config_tolerances.cpp test_config_free_views.cpp
                                            test_config_bounds.cpp
                 LIBS spancald_core)
target_compile_definitions(test_daemon_config PRIVATE SPANCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
spancal_add_test(test_daemon_commit SOURCES test_commit_store.cpp test_commit_revision.cpp
                                            test_committed_result.cpp
                 LIBS spancald_core)
# The reading example of docs/output-format.md, built as a reader would build it, run by the test.
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
add_executable(read_revision_example ${PROJECT_SOURCE_DIR}/docs/examples/read_revision.cpp)
target_link_libraries(read_revision_example PRIVATE opencv_core OpenSSL::Crypto spancal_warnings)
target_compile_definitions(test_daemon_commit PRIVATE
  READ_REVISION_EXAMPLE="$<TARGET_FILE:read_revision_example>"
  READ_REVISION_PY="${PROJECT_SOURCE_DIR}/docs/examples/read_revision.py")
add_dependencies(test_daemon_commit read_revision_example)
add_executable(commit_writer commit_writer.cpp)
target_link_libraries(commit_writer PRIVATE spancald_core spancal_warnings)
target_include_directories(commit_writer PRIVATE ${PROJECT_SOURCE_DIR}/tests)
spancal_add_test(test_daemon_commit_crash SOURCES test_commit_crash.cpp LIBS spancald_core)
target_compile_definitions(test_daemon_commit_crash PRIVATE COMMIT_WRITER="$<TARGET_FILE:commit_writer>")
add_dependencies(test_daemon_commit_crash commit_writer)
spancal_add_test(test_daemon_session SOURCES test_session_machine.cpp test_session_machine_free_views.cpp
                 LIBS spancald_core)
spancal_add_test(test_daemon_control SOURCES test_control.cpp test_control_schema.cpp
                 LIBS spancald_core
                 SERIAL Notify.WatchdogPingsAtHalfTheRequestedInterval)  # 8-11 pings in 1 s
spancal_add_test(test_daemon_e2e SOURCES test_service_e2e.cpp LIBS spancald_core)
spancal_add_test(test_daemon_faults SOURCES test_service_faults.cpp LIBS spancald_core)
spancal_add_test(test_daemon_fake_cameras SOURCES test_service_fake_cameras.cpp LIBS spancald_demo)
spancal_add_test(test_daemon_check SOURCES test_service_check.cpp LIBS spancald_demo)
# The control socket fuzzed through the real service in every session state
# (docs/reliability.md). It holds the service to issue 21's strict protocol (every command
# refuses the keys and values it does not know, naming the key); before that is merged it fails
# on every line a lax command carries out.
spancal_add_test(test_daemon_service_fuzz SOURCES test_service_fuzz.cpp LIBS spancald_demo)
# The demo of tools/demo.sh must keep working: a whole session on fake cameras, committed
# within its bounds (exit status 0).
add_test(NAME daemon_demo
         COMMAND sh -c "rm -rf \"$1\" && \"$2\" --out \"$1\" --log-level warn" sh
                 ${CMAKE_CURRENT_BINARY_DIR}/demo-out $<TARGET_FILE:spancald-demo>)
set_tests_properties(daemon_demo PROPERTIES TIMEOUT 300)
# Reliability (docs/reliability.md): the control server's limits, the real process under
# hostile input, and config/commit/session checks.
# Timed: answers within 1 s beside a flooding peer, an idle close within 3.5 s.
spancal_add_test(test_daemon_control_limits SOURCES test_control_limits.cpp LIBS spancald_core
                 SERIAL ControlLimits.OneFloodingPeerDoesNotStarveTheOthers
                        ControlLimits.IdleConnectionsAreClosedWatchersAreNot)
# Timed: < 0.6 s of CPU in 2 s while connections are held, status within 2 s.
spancal_add_test(test_daemon_process SOURCES test_spancald_process.cpp LIBS spancald_core
                 SERIAL SpancaldProcess.IdleConnectionsBeyondTheLimitAreRefusedWithoutSpinning
                        SpancaldProcess.DescriptorExhaustionIsAnsweredWithoutSpinning)
target_compile_definitions(test_daemon_process PRIVATE SPANCALD_BINARY="$<TARGET_FILE:spancald>"
                                                       SPANCAL_BINARY="$<TARGET_FILE:spancal>")
add_dependencies(test_daemon_process spancald spancal)
spancal_add_test(test_daemon_reliability SOURCES test_reliability.cpp test_config_fuzz.cpp
                 LIBS spancald_core)
target_compile_definitions(test_daemon_reliability PRIVATE SPANCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Issue 19: the committed revision as camera models, through a whole service session.
spancal_add_test(test_daemon_camera_models SOURCES test_service_camera_models.cpp
                 LIBS spancald_demo)
spancal_add_test(test_daemon_watch_commits SOURCES test_watch_commits.cpp LIBS spancald_core)
target_compile_definitions(test_daemon_watch_commits PRIVATE SPANCAL_BINARY="$<TARGET_FILE:spancal>")
add_dependencies(test_daemon_watch_commits spancal)
# The socket path and the output folder's lock in process (the real binary: tests/process), and
# the operator answered while 1000 connections are held (the real spancald and spancal).
spancal_add_test(test_daemon_instance_guard SOURCES test_instance_guard.cpp LIBS spancald_core)
spancal_add_test(test_daemon_control_operator SOURCES test_control_operator.cpp LIBS spancald_core
                 SERIAL OperatorAnswered.*)  # timed: status within 1 s
target_compile_definitions(test_daemon_control_operator
                           PRIVATE SPANCALD_BINARY="$<TARGET_FILE:spancald>"
                                   SPANCAL_BINARY="$<TARGET_FILE:spancal>")
add_dependencies(test_daemon_control_operator spancald spancal)
# Issue 19 items 5 and 6: one 1σ through gates, budget, compare and status; the report before
# `commit`; a stale last check. Runs the real `spancal` for status, compare and solve.
spancal_add_test(test_daemon_review SOURCES test_service_review.cpp LIBS spancald_core)
target_compile_definitions(test_daemon_review PRIVATE SPANCAL_CLI="$<TARGET_FILE:spancal>")
add_dependencies(test_daemon_review spancal)
# Issue 19 item 1: the committed revision's result record, read alike by every consumer; a commit
# without its record refused; a revision from before the record. Runs the real `spancal`.
spancal_add_test(test_daemon_committed_result SOURCES test_service_committed_result.cpp
                 LIBS spancald_core)
target_compile_definitions(test_daemon_committed_result PRIVATE SPANCAL_CLI="$<TARGET_FILE:spancal>")
add_dependencies(test_daemon_committed_result spancal)
