# Sources of calib/io are added here with target_sources(spancal_calib PRIVATE ...).
