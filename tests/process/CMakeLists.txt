# The spancald binary as its own process (docs/daemon.md "Tests"): GigE Vision fakes in a
# network namespace, the pipe GPIO, sessions, kill -9 and restart, SIGTERM.
spancal_add_test(test_spancald_process SOURCES test_spancald_process.cpp LIBS spancald_demo)
target_compile_definitions(test_spancald_process PRIVATE SPANCALD_BIN="$<TARGET_FILE:spancald>"
                                                        SPANCAL_CLI="$<TARGET_FILE:spancal>")
target_include_directories(test_spancald_process PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(test_spancald_process spancald spancal)
# The installer's tools (spancal cameras, config init) and spancald --check / start refusals.
spancal_add_test(test_rig_tools SOURCES test_rig_tools.cpp LIBS spancald_core)
target_compile_definitions(test_rig_tools PRIVATE SPANCALD_BIN="$<TARGET_FILE:spancald>"
                                                 SPANCAL_CLI="$<TARGET_FILE:spancal>")
target_include_directories(test_rig_tools PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(test_rig_tools spancald spancal)
# Both scenarios where no network namespace can be made: they cannot pass (tests/CMakeLists.txt).
spancal_add_cannot_run_test(test_spancald_process SpancaldProcess.SessionsKillsAndStopOverGigEVisionFakes)
spancal_add_cannot_run_test(test_rig_tools RigTools.CamerasConfigInitCheckAndTheImageSizeRefusal)
# The socket path and a second instance (docs/reliability.md): the real binary, no namespace.
spancal_add_test(test_instance_guard SOURCES test_instance_guard.cpp LIBS spancald_core)
target_compile_definitions(test_instance_guard PRIVATE SPANCALD_BIN="$<TARGET_FILE:spancald>"
                                                      SPANCAL_CLI="$<TARGET_FILE:spancal>")
target_include_directories(test_instance_guard PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(test_instance_guard spancald spancal)
# The shipped example (docs/examples/spancald.toml): --check, then a start, on GigE Vision fakes
# in a network namespace; and a broken copy --check refuses naming every start failure.
spancal_add_test(test_example_config SOURCES test_example_config.cpp LIBS spancald_core)
target_compile_definitions(test_example_config PRIVATE SPANCALD_BIN="$<TARGET_FILE:spancald>"
                                                      SPANCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(test_example_config PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(test_example_config spancald)
spancal_add_cannot_run_test(test_example_config ExampleConfig.ChecksAndStartsOnGigEVisionFakesAndCheckNamesEveryStartFailure)
