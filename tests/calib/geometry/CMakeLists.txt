spancal_add_test(test_calib_geometry SOURCES test_disc_projection.cpp test_minimal_solvers.cpp
                 LIBS spancal_calib)
