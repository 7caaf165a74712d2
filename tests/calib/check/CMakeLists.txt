spancal_add_test(test_calib_check SOURCES test_check_refined.cpp test_chi_square.cpp test_line_check.cpp
                                        test_rig_check.cpp LIBS spancal_calib)
# The rig checks' false-alarm rate over 300 unmoved checks each (issue 21).
spancal_add_test(test_calib_check_coverage SOURCES test_check_coverage.cpp LIBS spancal_calib)
