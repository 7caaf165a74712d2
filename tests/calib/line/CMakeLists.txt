spancal_add_test(test_calib_line
                 SOURCES test_line_completion.cpp test_line_linear.cpp test_line_solver.cpp
                         test_line_degenerate.cpp test_line_detector.cpp
                         test_line_leave_one_out.cpp test_line_rendered_bias.cpp
                         test_line_tolerances.cpp test_disc_centroid_jacobian.cpp
                         test_line_pipeline_threads.cpp test_bar_costs.cpp
                 LIBS spancal_calib)
# Monte Carlo coverage of the 1σ (issue 21): its own executable, so that it runs apart.
spancal_add_test(test_calib_line_coverage SOURCES test_line_coverage.cpp LIBS spancal_calib)
