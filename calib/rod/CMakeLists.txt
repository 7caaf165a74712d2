# calib/rod: method R (planar target on a rod with locating pins).
spancal_calib_floor(rod
  SOURCES rod_checks.cpp rod_joint_problem.cpp rod_problem.cpp rod_simulation.cpp rod_solver.cpp rod_gate.cpp
  USES core geometry intrinsics optim target)
