spancal_add_test(test_calib_check SOURCES test_check_refined.cpp test_chi_square.cpp test_line_check.cpp
                                        test_rig_check.cpp LIBS spancal_calib)
