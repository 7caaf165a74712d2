target_sources(spancal_calib PRIVATE camera.cpp method.cpp pose.cpp residual_scale.cpp)
