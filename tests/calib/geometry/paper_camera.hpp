#pragma once
// The camera of method R's experiment (Wu et al. 2018): Basler acA1300-60gm, 1282×1026,
// 8 mm lens, f ≈ 1601 px, k1 ≈ -0.07, p1 ≈ 0.008.
#include "calib/core/camera.hpp"

namespace spancal {

inline CameraIntrinsics paperCamera() {
  CameraIntrinsics c;
  c.fx = 1601.2;
  c.fy = 1600.8;
  c.cx = 640.3;
  c.cy = 512.7;
  c.dist.k1 = -0.07;
  c.dist.p1 = 0.008;
  c.width = 1282;
  c.height = 1026;
  return c;
}

}  // namespace spancal
