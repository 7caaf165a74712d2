# Sources of calib/optim are added here with target_sources(spancal_calib PRIVATE ...).
target_sources(spancal_calib PRIVATE covariance.cpp joint_covariance.cpp adjustment_covariance.cpp camera_chain.cpp
               pose_refinement.cpp model_fit_gate.cpp
               weighted_passes.cpp)
