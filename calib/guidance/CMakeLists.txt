target_sources(spancal_calib PRIVATE guidance.cpp image_figures.cpp)
