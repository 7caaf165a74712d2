# Checks of the systemd unit files (systemd/), in two parts (check_units.sh): the units, and
# sysusers/tmpfiles with the file permissions they give (root only).
set(units_check sh ${CMAKE_CURRENT_SOURCE_DIR}/check_units.sh ${PROJECT_SOURCE_DIR}/systemd /bin/true)
add_test(NAME systemd_units COMMAND ${units_check} 2.5 units)
add_test(NAME systemd_permissions COMMAND ${units_check} 2.5 permissions)
set_tests_properties(systemd_units systemd_permissions PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
# Negative control: the same check with an unreachable limit must fail at the exposure score,
# not for any other reason (a bare WILL_FAIL passed on any failure, a missing file too).
add_test(NAME systemd_units_limit_is_enforced COMMAND ${units_check} 0.5 units)
set_tests_properties(systemd_units_limit_is_enforced PROPERTIES
                     PASS_REGULAR_EXPRESSION "FAIL: exposure [0-9.]+ > 0\\.5" SKIP_RETURN_CODE 77
                     TIMEOUT 120)
# The example units a site copies to learn of a commit (docs/output-format.md).
add_test(NAME systemd_example_units
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_example_units.sh ${PROJECT_SOURCE_DIR}/systemd)
set_tests_properties(systemd_example_units PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
# Its negative control: a relative PathChanged= must be caught by systemd-analyze, not fail otherwise.
add_test(NAME systemd_example_units_check_can_fail
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_example_units.sh ${PROJECT_SOURCE_DIR}/systemd break)
set_tests_properties(systemd_example_units_check_can_fail PROPERTIES
                     PASS_REGULAR_EXPRESSION "FAIL: systemd-analyze verify" SKIP_RETURN_CODE 77
                     TIMEOUT 120)
