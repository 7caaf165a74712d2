# calib/optim: the adjustment's shared parts: costs, priors, weighted passes, covariance,
# camera chaining, the model-fit gate's core.
spancal_calib_floor(optim
  SOURCES covariance.cpp joint_covariance.cpp adjustment_covariance.cpp camera_chain.cpp
          pose_refinement.cpp model_fit_gate.cpp weighted_passes.cpp
  USES core geometry target
  LIBS Ceres::ceres)
