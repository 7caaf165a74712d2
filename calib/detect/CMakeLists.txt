# Sources of calib/detect are added here with target_sources(spancal_calib PRIVATE ...).
