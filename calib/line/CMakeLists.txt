# calib/line: method L, the one-dimensional target (Liu, Zhang, Wei 2008).
spancal_calib_floor(line
  SOURCES line_map.cpp essential.cpp line_linear.cpp line_simulation.cpp
          line_bundle.cpp line_solver.cpp line_checks.cpp line_detector.cpp line_gate.cpp
  USES core detect geometry optim render target
  LIBS ${OpenCV_LIBS})
