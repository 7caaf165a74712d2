target_sources(spancal_calib PRIVATE atomic_file.cpp input_file.cpp intrinsics_file.cpp json_file.cpp method_parts.cpp session.cpp result_record.cpp
                                     extrinsics_file.cpp camera_model_file.cpp)
