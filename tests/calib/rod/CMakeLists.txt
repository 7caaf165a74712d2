spancal_add_test(test_calib_rod SOURCES test_rod_solver.cpp test_rod_checks.cpp test_rod_tolerances.cpp
                 LIBS spancal_calib)
