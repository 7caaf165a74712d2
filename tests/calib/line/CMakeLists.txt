spancal_add_test(test_calib_line SOURCES test_line_completion.cpp test_line_linear.cpp test_line_solver.cpp
                 LIBS spancal_calib)
