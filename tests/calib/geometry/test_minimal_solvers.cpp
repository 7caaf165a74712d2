// Minimal solvers of method R: homography (DLT), pose from homography, point-set alignment.
#include <gtest/gtest.h>

#include <random>

#include "calib/core/error.hpp"
#include "calib/geometry/homography.hpp"
#include "calib/geometry/planar_pose.hpp"
#include "calib/geometry/point_set_alignment.hpp"
#include "calib/rod/rod_simulation.hpp"

namespace spancal {
namespace {

std::vector<Eigen::Vector2d> grid7x7() {
  std::vector<Eigen::Vector2d> g;
  for (int j = -3; j <= 3; ++j)
    for (int i = -3; i <= 3; ++i) g.emplace_back(60.0 * i, 60.0 * j);
  return g;
}

// The paper's eq. (7): target 1 in camera 1.
Pose paperPose1() {
  Eigen::Matrix3d R;
  R << 0.998559, -0.050244, -0.018862, 0.051312, 0.996807, 0.061178, 0.014728, -0.062058, 0.997949;
  Pose T = Pose::Identity();
  T.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  T.translation() << -36.182964, -69.930122, 852.774170;
  return T;
}

TEST(Homography, ExactOnNoiselessData) {
  const Pose T = makePose(Eigen::Vector3d(0.3, -0.4, 0.2), Eigen::Vector3d(20, -10, 800));
  std::vector<Eigen::Vector2d> img;
  for (const auto& p : grid7x7()) {
    const Eigen::Vector3d q = T * Eigen::Vector3d(p.x(), p.y(), 0);
    img.push_back(q.hnormalized());
  }
  const Eigen::Matrix3d H = homographyDlt(grid7x7(), img);
  for (size_t k = 0; k < img.size(); ++k)
    EXPECT_LT(((H * grid7x7()[k].homogeneous()).hnormalized() - img[k]).norm(), 1e-12);
  const Pose Te = poseFromHomography(H);
  EXPECT_LT(poseDifference(T, Te).rotation_arcsec, 1e-6);
  EXPECT_LT(poseDifference(T, Te).translation_mm, 1e-8);
}

TEST(Homography, RefusesTooFewOrCollinear) {
  std::vector<Eigen::Vector2d> p = {{0, 0}, {1, 0}, {0, 1}};
  EXPECT_THROW(homographyDlt(p, p), SolveError);
  std::vector<Eigen::Vector2d> line = {{0, 0}, {1, 1}, {2, 2}, {3, 3}, {4, 4}};
  EXPECT_THROW(homographyDlt(line, line), SolveError);
}

TEST(PlanarPose, InitialValueWithDistortionAndNoise) {
  const CameraIntrinsics cam = paperIntrinsics(0);
  const Pose T = paperPose1();
  std::mt19937 rng(5);
  std::normal_distribution<double> N(0, 0.05);
  std::vector<Eigen::Vector2d> px;
  for (const auto& p : grid7x7())
    px.push_back(cam.project(T * Eigen::Vector3d(p.x(), p.y(), 0)) +
                 Eigen::Vector2d(N(rng), N(rng)));
  const Pose Te = planarPoseInitial(cam, grid7x7(), px);
  // An initial value: ~1 arcmin and ~1 mm at 0.05 px noise on a 360 mm target at 850 mm.
  EXPECT_LT(poseDifference(T, Te).rotation_arcsec, 120);
  EXPECT_LT(poseDifference(T, Te).translation_mm, 2);
}

TEST(PointSetAlignment, RecoversTransformAndRms) {
  const Pose T =
      makePose(Eigen::Vector3d(0.05, -0.13, 0.07), Eigen::Vector3d(2447.85, 51.07, 43.65));
  std::vector<Eigen::Vector3d> a, b;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> U(-200, 200);
  for (int k = 0; k < 30; ++k) {
    b.emplace_back(U(rng), U(rng), 800 + U(rng));
    a.push_back(T * b.back());
  }
  const auto al = alignPointSets(a, b);
  EXPECT_LT(poseDifference(T, al.T_a_b).rotation_arcsec, 1e-6);
  EXPECT_LT(poseDifference(T, al.T_a_b).translation_mm, 1e-8);
  EXPECT_LT(al.rms_mm, 1e-9);
  a[0].x() += 3.0;  // one point off by 3 mm shows up in the RMS
  EXPECT_GT(alignPointSets(a, b).rms_mm, 0.3);
}

TEST(PointSetAlignment, RefusesCollinearAndMismatch) {
  std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {5, 0, 0}};
  EXPECT_THROW(alignPointSets(line, line), SolveError);
  std::vector<Eigen::Vector3d> three = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_THROW(alignPointSets(three, line), SolveError);
  EXPECT_NO_THROW(alignPointSets(three, three));
}

}  // namespace
}  // namespace spancal
