spancal_add_test(test_calib_line SOURCES test_line_completion.cpp test_line_linear.cpp
                 LIBS spancal_calib)
