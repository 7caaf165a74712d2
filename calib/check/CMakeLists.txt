# calib/check: has the rig moved? The rig checks of both methods.
spancal_calib_floor(check
  SOURCES check_common.cpp check_inputs.cpp check_report.cpp check_session.cpp chi_square.cpp
          line_check.cpp line_check_fit.cpp rig_check.cpp
  USES core io line optim pipeline report rod target
  LIBS nlohmann_json::nlohmann_json)
