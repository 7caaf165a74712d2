# Sources of calib/intrinsics are added here with target_sources(spancal_calib PRIVATE ...).
