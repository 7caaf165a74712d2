#pragma once
// Rigid transforms. `T_a_b` maps coordinates in frame b into frame a: p_a = T_a_b * p_b.
// In optimisation a pose is 6 doubles: angle-axis rotation (rad) then translation (mm),
// "pose6" below, the layout ceres::AngleAxisRotatePoint expects.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

namespace spancal {

using Pose = Eigen::Isometry3d;
using Pose6 = std::array<double, 6>;

Pose poseFromPose6(const Pose6& p);
Pose6 pose6FromPose(const Pose& T);
Pose makePose(const Eigen::Vector3d& angle_axis_rad, const Eigen::Vector3d& t_mm);

// Rotation angle of R, in arcseconds (0 for the identity).
double rotationAngleArcsec(const Eigen::Matrix3d& R);
// Difference between two poses: rotation angle (arcsec) and translation distance (mm) of
// A^-1 * B, i.e. how far B is from A measured in A's target frame.
struct PoseDifference {
  double rotation_arcsec = 0;
  double translation_mm = 0;
};
PoseDifference poseDifference(const Pose& A, const Pose& B);

constexpr double kRadToArcsec = 180.0 / 3.14159265358979323846 * 3600.0;

}  // namespace spancal
