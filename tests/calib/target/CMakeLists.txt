spancal_add_test(test_calib_target SOURCES test_circle_grid_target.cpp test_bar_target.cpp
                 LIBS spancal_calib)
