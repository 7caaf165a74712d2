# Sources of calib/rod (method R) are added here with target_sources(spancal_calib PRIVATE ...).
target_sources(spancal_calib PRIVATE rod_checks.cpp rod_problem.cpp rod_simulation.cpp
                                     rod_solver.cpp rod_gate.cpp)
