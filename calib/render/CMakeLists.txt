# Sources of calib/render are added here with target_sources(spancal_calib PRIVATE ...).
