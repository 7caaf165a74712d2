spancal_add_test(test_calib_io SOURCES test_json_file.cpp test_intrinsics_file.cpp test_session.cpp
                 test_session_tolerances.cpp test_session_free_views.cpp
                 test_input_limits.cpp test_loader_fuzz.cpp
                 test_atomic_file.cpp test_extrinsics_file.cpp test_result_record.cpp LIBS spancal_calib
                 SERIAL InputLimits.OversizedFileIsRefusedBeforeReading)  # within 1 s
