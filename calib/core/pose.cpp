#include "calib/core/pose.hpp"

#include <algorithm>
#include <cmath>

namespace spancal {

Pose poseFromPose6(const Pose6& p) {
  return makePose(Eigen::Vector3d(p[0], p[1], p[2]), Eigen::Vector3d(p[3], p[4], p[5]));
}

Pose makePose(const Eigen::Vector3d& angle_axis_rad, const Eigen::Vector3d& t_mm) {
  Pose T = Pose::Identity();
  const double angle = angle_axis_rad.norm();
  if (angle > 0) T.linear() = Eigen::AngleAxisd(angle, angle_axis_rad / angle).toRotationMatrix();
  T.translation() = t_mm;
  return T;
}

Pose6 pose6FromPose(const Pose& T) {
  const Eigen::AngleAxisd aa(T.rotation());
  const Eigen::Vector3d r = aa.axis() * aa.angle();
  const Eigen::Vector3d t = T.translation();
  return {r.x(), r.y(), r.z(), t.x(), t.y(), t.z()};
}

double rotationAngleArcsec(const Eigen::Matrix3d& R) {
  // atan2 form: accurate for small angles, where acos((tr-1)/2) loses half the digits.
  const Eigen::Vector3d axis_sin(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  const double s = 0.5 * axis_sin.norm();
  const double c = 0.5 * (R.trace() - 1.0);
  return std::atan2(s, c) * kRadToArcsec;
}

PoseDifference poseDifference(const Pose& A, const Pose& B) {
  const Pose D = A.inverse() * B;
  return {rotationAngleArcsec(D.rotation()), D.translation().norm()};
}

}  // namespace spancal
