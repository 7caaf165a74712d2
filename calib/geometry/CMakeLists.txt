# Sources of calib/geometry are added here with target_sources(spancal_calib PRIVATE ...).
