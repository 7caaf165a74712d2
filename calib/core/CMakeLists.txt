# calib/core: cameras, poses, extrinsics, the method names, errors, parallelFor.
spancal_calib_floor(core
  SOURCES camera.cpp extrinsics.cpp method.cpp parallel.cpp pose.cpp residual_scale.cpp
  LIBS Eigen3::Eigen Threads::Threads)
