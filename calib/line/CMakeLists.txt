# Sources of calib/line are added here with target_sources(spancal_calib PRIVATE ...).
