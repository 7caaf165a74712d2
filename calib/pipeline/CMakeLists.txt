target_sources(spancal_calib PRIVATE rod_pipeline.cpp line_pipeline.cpp calibration_method.cpp result_records.cpp)
