# Checks of the systemd unit files (systemd/).
add_test(NAME systemd_units
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_units.sh ${PROJECT_SOURCE_DIR}/systemd /bin/true 2.5)
set_tests_properties(systemd_units PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
# Negative control: the same check with an unreachable limit must fail at that limit, matched by
# its message (WILL_FAIL passed on any failure, a script that could not run at all included).
add_test(NAME systemd_units_limit_is_enforced
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/expect_limit_failure.sh
                 ${CMAKE_CURRENT_SOURCE_DIR}/check_units.sh ${PROJECT_SOURCE_DIR}/systemd 0.5)
set_tests_properties(systemd_units_limit_is_enforced PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
