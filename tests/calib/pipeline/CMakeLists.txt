spancal_add_test(test_calib_pipeline SOURCES test_rod_pipeline.cpp test_rod_gate.cpp test_calibration_method.cpp
                 LIBS spancal_calib)
