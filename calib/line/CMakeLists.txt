# Method L: one-dimensional target (Liu, Zhang, Wei 2008).
target_sources(spancal_calib PRIVATE bar_target.cpp line_map.cpp essential.cpp line_linear.cpp
                                     line_simulation.cpp line_bundle.cpp line_solver.cpp
                                     line_checks.cpp line_detector.cpp line_gate.cpp)
