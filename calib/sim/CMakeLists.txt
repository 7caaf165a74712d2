target_sources(spancal_calib PRIVATE rod_rig.cpp rod_session.cpp)
