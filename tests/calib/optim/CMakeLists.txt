spancal_add_test(test_calib_optim SOURCES test_optim.cpp test_covariance.cpp LIBS spancal_calib)
