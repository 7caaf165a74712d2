#include <gtest/gtest.h>

#include "calib/core/pose.hpp"

namespace spancal {
namespace {

TEST(Pose, Pose6RoundTrip) {
  const Pose T = makePose(Eigen::Vector3d(0.1, -0.4, 0.25), Eigen::Vector3d(2447.8, 51.1, 43.6));
  const Pose back = poseFromPose6(pose6FromPose(T));
  EXPECT_LT((back.matrix() - T.matrix()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Pose, RotationAngleIsAccurateForTinyAngles) {
  const double angle_rad = 1e-8;  // 0.002 arcsec
  const Pose T = makePose(Eigen::Vector3d(0, angle_rad, 0), Eigen::Vector3d::Zero());
  EXPECT_NEAR(rotationAngleArcsec(T.rotation()), angle_rad * kRadToArcsec, 1e-9);
}

TEST(Pose, DifferenceOfIdenticalPosesIsZeroAndOfShiftedIsTheShift) {
  const Pose A = makePose(Eigen::Vector3d(0.3, 0.2, 0.1), Eigen::Vector3d(10, 20, 30));
  Pose B = A;
  EXPECT_NEAR(poseDifference(A, B).translation_mm, 0, 1e-12);
  B = A * makePose(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0.05, 0));
  EXPECT_NEAR(poseDifference(A, B).translation_mm, 0.05, 1e-12);
  EXPECT_NEAR(poseDifference(A, B).rotation_arcsec, 0, 1e-6);
}

}  // namespace
}  // namespace spancal
