target_sources(spancal_calib PRIVATE rod_session.cpp line_session.cpp rig_simulation.cpp rod_mistakes.cpp)
