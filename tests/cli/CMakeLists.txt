spancal_add_test(test_cli SOURCES test_cli.cpp LIBS spancal_calib)
target_compile_definitions(test_cli PRIVATE SPANCAL_CLI="$<TARGET_FILE:spancal>")
add_dependencies(test_cli spancal)
