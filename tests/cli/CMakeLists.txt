spancal_add_test(test_cli SOURCES test_cli.cpp LIBS spancal_calib)
target_compile_definitions(test_cli PRIVATE SPANCAL_CLI="$<TARGET_FILE:spancal>")
add_dependencies(test_cli spancal)
# CliFocus: a frame within 1.2 s of each trigger.
spancal_add_test(test_cli_report SOURCES test_report.cpp LIBS spancal_calib
                 SERIAL CliFocus.PrintsLiveFiguresForFakeCameras)
target_compile_definitions(test_cli_report PRIVATE SPANCAL_CLI="$<TARGET_FILE:spancal>")
add_dependencies(test_cli_report spancal)
spancal_add_test(test_cli_verify SOURCES test_verify.cpp LIBS spancal_calib)
target_compile_definitions(test_cli_verify PRIVATE SPANCAL_CLI="$<TARGET_FILE:spancal>")
add_dependencies(test_cli_verify spancal)
spancal_add_test(test_cli_solve SOURCES test_solve.cpp LIBS spancal_calib)
target_compile_definitions(test_cli_solve PRIVATE SPANCAL_CLI="$<TARGET_FILE:spancal>")
add_dependencies(test_cli_solve spancal)
