target_sources(spancal_calib PRIVATE session_detection.cpp rod_pipeline.cpp line_pipeline.cpp
                                    result_records.cpp)
