# Checks of the developer tools (tools/).
add_test(NAME tools_check_disk
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_disk_test.sh ${PROJECT_SOURCE_DIR}/tools/check-disk.sh)
set_tests_properties(tools_check_disk PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)
# tools/try-live.sh end to end: the real spancald on GigE Vision fakes, driven by the client.
add_test(NAME tools_try_live
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/try_live_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(tools_try_live PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
# spancal(1) against the CLI's own --help: every command and option it names exists, every
# subcommand has an entry (docs/man/spancal.1 cannot drift from the program).
add_test(NAME tools_man_page
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/man_page_test.py
                 ${PROJECT_SOURCE_DIR}/docs/man/spancal.1 $<TARGET_FILE:spancal>)
set_tests_properties(tools_man_page PROPERTIES TIMEOUT 60)
# tools/demo.sh empties --out only when it is a demo's own folder (or empty or new).
add_test(NAME tools_demo_out
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo_out_test.sh ${PROJECT_SOURCE_DIR}/tools/demo.sh)
set_tests_properties(tools_demo_out PROPERTIES TIMEOUT 60)
