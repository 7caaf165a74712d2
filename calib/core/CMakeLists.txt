target_sources(spancal_calib PRIVATE camera.cpp pose.cpp residual_scale.cpp)
