spancal_add_test(test_calib_sim SOURCES test_rod_rig.cpp test_rod_session.cpp LIBS spancal_calib)
