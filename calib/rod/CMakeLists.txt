# Sources of calib/rod are added here with target_sources(spancal_calib PRIVATE ...).
