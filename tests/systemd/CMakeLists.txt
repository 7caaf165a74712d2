# Checks of the systemd unit files (systemd/).
add_test(NAME systemd_units
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_units.sh ${PROJECT_SOURCE_DIR}/systemd /bin/true 2.5)
set_tests_properties(systemd_units PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
# Negative control: the same check with an unreachable limit must fail.
add_test(NAME systemd_units_limit_is_enforced
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_units.sh ${PROJECT_SOURCE_DIR}/systemd /bin/true 0.5)
set_tests_properties(systemd_units_limit_is_enforced PROPERTIES WILL_FAIL TRUE SKIP_RETURN_CODE 77 TIMEOUT 120)
# The example units a site copies to learn of a commit (docs/output-format.md).
add_test(NAME systemd_example_units
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_example_units.sh ${PROJECT_SOURCE_DIR}/systemd)
set_tests_properties(systemd_example_units PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
add_test(NAME systemd_example_units_check_can_fail
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_example_units.sh ${PROJECT_SOURCE_DIR}/systemd break)
set_tests_properties(systemd_example_units_check_can_fail PROPERTIES WILL_FAIL TRUE SKIP_RETURN_CODE 77 TIMEOUT 120)
