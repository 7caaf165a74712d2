spancal_add_test(test_calib_optim SOURCES test_optim.cpp test_covariance.cpp test_joint_covariance.cpp
                 test_weighted_passes.cpp test_adjustment_covariance.cpp
                 test_camera_chain.cpp LIBS spancal_calib)
