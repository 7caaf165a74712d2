spancal_add_test(test_calib_rod SOURCES test_rod_solver.cpp test_rod_checks.cpp test_rod_tolerances.cpp
                 LIBS spancal_calib)
# Monte Carlo coverage of the 1σ (issue 21): its own executable, so that it runs apart.
spancal_add_test(test_calib_rod_coverage SOURCES test_rod_coverage.cpp LIBS spancal_calib)
# Free views per camera (issue 24): the intrinsics estimated in the joint adjustment.
spancal_add_test(test_calib_rod_free_views SOURCES test_rod_free_views.cpp LIBS spancal_calib)
