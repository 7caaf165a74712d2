target_sources(spancal_calib PRIVATE atomic_file.cpp input_file.cpp intrinsics_file.cpp json_file.cpp session.cpp
                                     extrinsics_file.cpp)
