// Cost functors, pose refinement and covariance conversion (calib/optim).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>

#include "calib/core/error.hpp"
#include "calib/optim/covariance.hpp"
#include "calib/optim/pose_math.hpp"
#include "calib/optim/pose_refinement.hpp"
#include "calib/rod/rod_simulation.hpp"

namespace spancal {
namespace {

TEST(PoseMath, ChainMatchesPoseComposition) {
  const Pose T_base_cam =
      makePose(Eigen::Vector3d(0.02, -0.13, 0.08), Eigen::Vector3d(2447, 51, 43));
  const Pose T_base_rod =
      makePose(Eigen::Vector3d(-0.05, 0.03, 0.2), Eigen::Vector3d(-36, -70, 852));
  const double s[3] = {2340, 0, 0};
  const Pose6 a = pose6FromPose(T_base_cam), b = pose6FromPose(T_base_rod);
  double R[9], t[3];
  camTargetFromRod(a.data(), b.data(), s, R, t);
  const Pose expect = T_base_cam.inverse() * T_base_rod * Pose(Eigen::Translation3d(2340, 0, 0));
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> Rm(R);
  EXPECT_LT((Rm - expect.rotation()).norm(), 1e-12);
  EXPECT_LT((Eigen::Vector3d(t[0], t[1], t[2]) - expect.translation()).norm(), 1e-9);
  baseTargetFromRod(b.data(), s, R, t);
  const Pose expect0 = T_base_rod * Pose(Eigen::Translation3d(2340, 0, 0));
  EXPECT_LT((Eigen::Vector3d(t[0], t[1], t[2]) - expect0.translation()).norm(), 1e-9);
}

TEST(Covariance, LeftJacobianIsThePerturbationMap) {
  // R(r + dr) = exp([J_l(r) dr]x) R(r) to first order.
  const Eigen::Vector3d r(0.4, -1.1, 2.0), dr(1e-6, -2e-6, 1.5e-6);
  const Eigen::Matrix3d R0 = makePose(r, Eigen::Vector3d::Zero()).rotation();
  const Eigen::Matrix3d R1 = makePose(r + dr, Eigen::Vector3d::Zero()).rotation();
  const Eigen::AngleAxisd d(R1 * R0.transpose());
  const Eigen::Vector3d dtheta = d.axis() * d.angle();
  EXPECT_LT((dtheta - so3LeftJacobian(r) * dr).norm(), 1e-11);
  EXPECT_LT((so3LeftJacobian(Eigen::Vector3d::Zero()) - Eigen::Matrix3d::Identity()).norm(), 1e-15);
}

struct ViewCase {
  CameraIntrinsics cam;
  CircleGridTarget target{CircleGridTargetConfig{}};
  Pose T;
  CircleObservations obs;
};

// One view of the paper's rig with true area centroids + noise.
ViewCase viewCase(double noise, uint64_t seed) {
  RodSimOptions o;
  o.placements = 2;
  o.seed = 3;
  RodSimulation sim = simulateRodRig(o);
  simulateRodObservations(sim.input, sim.truth, CentreModel::AreaCentroid, noise, seed);
  ViewCase v;
  v.cam = sim.input.cameras[1].intrinsics;
  const TargetView& view = sim.input.views[3];  // placement 1, cam2 (rolled rod: a tilted view)
  v.T = sim.truth.T_base_cam[1].inverse() * sim.truth.T_base_rod.at(1) *
        Pose(Eigen::Translation3d(sim.input.rod.offset(1)));
  v.obs = view.circles;
  return v;
}

Eigen::Matrix<double, 6, 1> err(const Pose& truth, const Pose& est) {
  const Eigen::AngleAxisd aa(est.rotation() * truth.rotation().transpose());
  Eigen::Matrix<double, 6, 1> e;
  e << aa.axis() * aa.angle(), est.translation() - truth.translation();
  return e;
}

TEST(PoseRefinement, CentroidModelUnbiasedPointModelBiased) {
  const ViewCase v = viewCase(0.005, 1);
  TargetPoseOptions c, p;
  p.centre_model = CentreModel::ProjectedCentre;
  const auto rc = estimateTargetPose(v.cam, v.target, v.obs, c, "test view");
  const auto rp = estimateTargetPose(v.cam, v.target, v.obs, p, "test view");
  const auto ec = err(v.T, rc.T_cam_target), ep = err(v.T, rp.T_cam_target);
  std::printf(
      "single view at 0.005 px: centroid model σ0 %.4f px, error %.4f mm; point model "
      "σ0 %.4f px, error %.4f mm\n",
      rc.sigma0_px, ec.tail<3>().norm(), rp.sigma0_px, ep.tail<3>().norm());
  EXPECT_NEAR(rc.sigma0_px, 0.005, 0.0015);
  EXPECT_GT(rp.sigma0_px, 4 * rc.sigma0_px);
  EXPECT_LT(ec.dot(rc.covariance.ldlt().solve(ec)), 22.46);
  EXPECT_GT(ep.dot(rc.covariance.ldlt().solve(ep)), 100);
}

TEST(PoseRefinement, CovarianceAgreesWithMonteCarlo) {
  const int trials = 60;
  double mean_m2 = 0;
  for (int k = 0; k < trials; ++k) {
    const ViewCase v = viewCase(0.05, 100 + static_cast<uint64_t>(k));
    const auto r = estimateTargetPose(v.cam, v.target, v.obs, {}, "mc");
    const auto e = err(v.T, r.T_cam_target);
    mean_m2 += e.dot(r.covariance.ldlt().solve(e)) / trials;
  }
  std::printf("single-view pose, %d trials: mean Mahalanobis² %.2f (expect 6)\n", trials, mean_m2);
  EXPECT_GT(mean_m2, 6 * 0.7);
  EXPECT_LT(mean_m2, 6 * 1.4);
}

TEST(PoseRefinement, RefusesBadViews) {
  ViewCase v = viewCase(0.05, 2);
  CircleObservations three(v.obs.begin(), v.obs.begin() + 3);
  EXPECT_THROW(estimateTargetPose(v.cam, v.target, three, {}, "cam2"), SolveError);
  CircleObservations dup = v.obs;
  dup[1].id = dup[0].id;
  EXPECT_THROW(estimateTargetPose(v.cam, v.target, dup, {}, "cam2"), SolveError);
  CircleObservations line;  // one row of the grid: collinear
  for (const auto& o : v.obs)
    if (v.target.circle(o.id).j == 2) line.push_back(o);
  ASSERT_GE(line.size(), 4u);
  try {
    estimateTargetPose(v.cam, v.target, line, {}, "camera cam2, placement 1");
    ADD_FAILURE() << "collinear circles accepted";
  } catch (const SolveError& e) {
    EXPECT_NE(std::string(e.what()).find("camera cam2, placement 1"), std::string::npos);
  }
}

}  // namespace
}  // namespace spancal
