target_sources(spancal_calib PRIVATE camera.cpp extrinsics.cpp method.cpp parallel.cpp pose.cpp
                                     residual_scale.cpp)
