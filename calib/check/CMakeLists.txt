# Sources of calib/check (has the rig moved?) are added here with target_sources().
target_sources(spancal_calib PRIVATE check_common.cpp check_inputs.cpp check_report.cpp
                                    check_session.cpp chi_square.cpp line_check.cpp
                                    line_check_fit.cpp rig_check.cpp)
