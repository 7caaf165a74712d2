spancal_add_test(test_calib_core
                 SOURCES test_camera.cpp test_camera_sigma.cpp test_method.cpp test_parallel.cpp
                         test_pose.cpp
                 LIBS spancal_calib)
