# Sources of calib/optim are added here with target_sources(spancal_calib PRIVATE ...).
