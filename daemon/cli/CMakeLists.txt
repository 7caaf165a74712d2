# spancal: the command-line tool (offline simulate / solve / compare; later the daemon client).
add_executable(spancal main.cpp simulate_command.cpp solve_command.cpp compare_command.cpp
                       intrinsics_command.cpp client_command.cpp rig_commands.cpp
                       report_command.cpp focus_command.cpp verify_command.cpp
                       watch_commits.cpp result_source.cpp)
target_link_libraries(spancal PRIVATE spancal_calib spancal_daemon_common spancal_version CLI11::CLI11
                                      spancal_warnings)
install(TARGETS spancal DESTINATION ${CMAKE_INSTALL_BINDIR})
