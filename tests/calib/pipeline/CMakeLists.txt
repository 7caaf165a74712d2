spancal_add_test(test_calib_pipeline SOURCES test_rod_pipeline.cpp test_rod_gate.cpp test_rod_gate_rigs.cpp test_result_records.cpp
                 test_session_detection.cpp test_session_free_views.cpp
                 LIBS spancal_calib)
# Monte Carlo coverage of the 1σ with stated tolerances, both methods (issue 21).
spancal_add_test(test_calib_pipeline_coverage SOURCES test_tolerance_coverage.cpp LIBS spancal_calib)
# Method L's model-fit gate naming input mistakes on rigs unlike the default (issue 24).
spancal_add_test(test_calib_pipeline_line_gate SOURCES test_line_gate_rigs.cpp LIBS spancal_calib)
