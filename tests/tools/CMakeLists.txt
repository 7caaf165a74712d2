# Checks of the developer tools (tools/).
add_test(NAME tools_check_disk
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_disk_test.sh ${PROJECT_SOURCE_DIR}/tools/check-disk.sh)
set_tests_properties(tools_check_disk PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)
