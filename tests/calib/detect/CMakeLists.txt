spancal_add_test(test_calib_detect SOURCES test_blob.cpp test_circle_grid.cpp
                 test_perspective_bias.cpp test_band_classify.cpp LIBS spancal_calib)
