#pragma once
// Method R's reference set-up (Wu et al. 2018): Basler acA1300 1282×1026, 8 mm lens,
// f ≈ 1601 px, k1 = -0.07, p1 = 0.008, target 7×7 / 60 mm / Ø60 Ø30 Ø15 at 740-850 mm.
// Shared by the render and detect tests.
#include <Eigen/Geometry>

#include "calib/core/camera.hpp"
#include "calib/core/pose.hpp"

namespace spancal::testrig {

inline CameraIntrinsics referenceCamera() {
  CameraIntrinsics c;
  c.fx = 1601.2;
  c.fy = 1600.7;
  c.cx = 623.4;
  c.cy = 542.1;
  c.skew = 0.3;
  c.dist.k1 = -0.07;
  c.dist.p1 = 0.008;
  c.width = 1282;
  c.height = 1026;
  return c;
}

// Target origin at (x, y, distance) in the camera frame, rotated by `tilt_rad` about an
// in-plane axis at angle `axis_rad` from target X, then by `roll_rad` about the optical axis.
inline Pose targetPose(double distance_mm, double tilt_rad, double axis_rad = 0,
                       double roll_rad = 0, double x_mm = 0, double y_mm = 0) {
  const Eigen::Vector3d axis(std::cos(axis_rad), std::sin(axis_rad), 0);
  Pose T = Pose::Identity();
  T.linear() =
      (Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(tilt_rad, axis))
          .toRotationMatrix();
  T.translation() = Eigen::Vector3d(x_mm, y_mm, distance_mm);
  return T;
}

}  // namespace spancal::testrig
