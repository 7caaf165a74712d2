// Method L end to end (line_solver.hpp) on simulated observations: the paper's two-camera
// set-up and a three-camera rig, against the ground truth; bad input refused.
#include <gtest/gtest.h>

#include "calib/core/error.hpp"
#include "calib/line/line_checks.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"

namespace spancal {
namespace {

PoseDifference errorOf(const ExtrinsicsSolution& s, const LineSimSession& sim,
                       const std::string& cam) {
  const auto T = posesOf(s);
  for (const auto& c : sim.truth)
    if (c.name == cam) return poseDifference(c.T_base_cam, T.at(cam));
  ADD_FAILURE() << "no camera " << cam;
  return {};
}

TEST(LineSolver, PaperSetUpAdjustedBeatsLinearAndMatchesTruth) {
  LineSimConfig cfg;
  cfg.noise_px = 0.05;
  cfg.seed = 7;
  const LineSimSession sim = simulateLineSession(cfg);
  const LineSolveReport rep = solveLineDetailed(sim.input);
  const auto el = errorOf(rep.linear, sim, "cam2"), ea = errorOf(rep.adjusted, sim, "cam2");
  std::printf("linear %.1f\" %.3f mm, adjusted %.1f\" %.3f mm, sigma0 %.4f px, 1sigma t %s mm\n",
              el.rotation_arcsec, el.translation_mm, ea.rotation_arcsec, ea.translation_mm,
              rep.adjusted.sigma0_px, "");
  std::cout << rep.adjusted.cameras[1].sigma_rotation_arcsec.transpose() << " | "
            << rep.adjusted.cameras[1].sigma_translation_mm.transpose() << "\n";
  EXPECT_EQ(rep.adjusted.method, "L-bundle");
  EXPECT_LT(ea.translation_mm, el.translation_mm);
  EXPECT_LT(ea.rotation_arcsec, el.rotation_arcsec);
  EXPECT_NEAR(rep.adjusted.sigma0_px, 0.05, 0.01);
  // Within 4 sigma of the predicted uncertainty.
  const auto& c = rep.adjusted.cameras[1];
  EXPECT_LT(ea.translation_mm, 4 * c.sigma_translation_mm.norm());
  EXPECT_LT(ea.rotation_arcsec, 4 * c.sigma_rotation_arcsec.norm());
}

TEST(LineSolver, ThreeCamerasJointAndPairwise) {
  LineSimConfig cfg;
  cfg.cameras = paperRig(true);
  cfg.target.camera_ranges["cam3"] = {11, 20};
  cfg.noise_px = 0.05;
  cfg.placements = 30;
  const LineSimSession sim = simulateLineSession(cfg);
  for (auto scheme : {LineScheme::Joint, LineScheme::PairwiseToBase}) {
    LineSolveOptions opt;
    opt.scheme = scheme;
    const LineSolveReport rep = solveLineDetailed(sim.input, opt);
    for (const char* cam : {"cam2", "cam3"}) {
      const auto el = errorOf(rep.linear, sim, cam), ea = errorOf(rep.adjusted, sim, cam);
      std::printf("%s %s: linear %.1f\" %.3f mm, adjusted %.1f\" %.3f mm\n",
                  rep.adjusted.method.c_str(), cam, el.rotation_arcsec, el.translation_mm,
                  ea.rotation_arcsec, ea.translation_mm);
      EXPECT_LT(ea.translation_mm, 1.0);
      EXPECT_LT(ea.rotation_arcsec, 60);
    }
  }
}

}  // namespace
}  // namespace spancal

namespace spancal {
namespace {

TEST(LineChecks, PaperDistanceMetricAndLeaveOneOut) {
  LineSimConfig cfg;
  cfg.noise_px = 0.05;
  cfg.seed = 11;
  const LineSimSession sim = simulateLineSession(cfg);
  const LineSolveReport rep = solveLineDetailed(sim.input);
  const BarTarget target(sim.input.target);
  const DistanceCheck d =
      checkPointDistances(target, sim.input.cameras, posesOf(rep.adjusted), sim.evaluation_views);
  // With the true extrinsics the same metric is pure triangulation noise.
  std::map<std::string, Pose> T_true;
  for (const auto& c : sim.truth) T_true[c.name] = c.T_base_cam;
  const DistanceCheck d0 =
      checkPointDistances(target, sim.input.cameras, T_true, sim.evaluation_views);
  std::printf("paper metric: %.4f mm over %d pairs (true extrinsics: %.4f mm)\n", d.rms_mm, d.pairs,
              d0.rms_mm);
  EXPECT_EQ(d.pairs, 3 * 21);
  EXPECT_LT(d.rms_mm, 0.2);
  // A wrong calibration (1 deg off) is clearly worse.
  auto T_bad = posesOf(rep.adjusted);
  T_bad["cam2"].linear() = T_bad["cam2"].linear() *
                           Eigen::AngleAxisd(0.0175, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_GT(checkPointDistances(target, sim.input.cameras, T_bad, sim.evaluation_views).rms_mm,
            3 * d.rms_mm);

  const LeaveOneOutCheck loo = leaveOnePlacementOut(sim.input, {}, rep, 4);
  ASSERT_EQ(loo.placements.size(), 4u);
  std::printf("leave-one-out: predicted %.4f px, fitted %.4f px\n", loo.predicted_rms_px,
              loo.fitted_rms_px);
  EXPECT_GT(loo.predicted_rms_px, 0.5 * cfg.noise_px);
  EXPECT_LT(loo.predicted_rms_px, 2 * cfg.noise_px);
  EXPECT_LT(loo.placements[0].translation_change_mm, 0.1);
}

}  // namespace
}  // namespace spancal

namespace spancal {
namespace {

TEST(LineSolver, DiscCentroidModelRemovesTheAreaCentroidBias) {
  LineSimConfig cfg;
  cfg.noise_px = 0;  // the bias alone
  cfg.centre = SimCentreModel::AreaCentroid;
  cfg.placements = 12;
  cfg.target.diameter_mm = 12;  // large discs: a bias well above numerical noise
  cfg.target.marker_diameter_mm = 15;
  const LineSimSession sim = simulateLineSession(cfg);
  LineSolveOptions point_model;
  point_model.bundle.disc_centroid_model = false;
  const auto point = errorOf(solveLine(sim.input, point_model), sim, "cam2");
  const ExtrinsicsSolution s = solveLine(sim.input);  // the default: the disc model
  const auto disc = errorOf(s, sim, "cam2");
  std::printf("bias only: point model %.3f\" %.5f mm, disc model %.3f\" %.5f mm, sigma0 %.2g px\n",
              point.rotation_arcsec, point.translation_mm, disc.rotation_arcsec,
              disc.translation_mm, s.sigma0_px);
  EXPECT_LT(disc.translation_mm, 0.3 * point.translation_mm);
  EXPECT_LT(s.sigma0_px, 1e-3);
}

}  // namespace
}  // namespace spancal

namespace spancal {
namespace {

// Placements seen by cameras 2 and 3 but not the base camera: only the joint adjustment can
// use them, and its predicted uncertainty is smaller than the pair-wise one.
TEST(LineSolver, JointUsesPlacementsTheBaseCameraDoesNotSee) {
  LineSimConfig cfg;
  cfg.cameras = paperRig(true);
  cfg.target.camera_ranges = {{"cam1", {7, 13}}, {"cam2", {11, 20}}, {"cam3", {0, 9}}};
  cfg.placements = 30;
  cfg.evaluation_placements = 0;
  cfg.noise_px = 0.05;
  cfg.min_depth_mm = 800;
  cfg.max_depth_mm = 1000;
  LineSimSession sim = simulateLineSession(cfg);
  // Hide the base camera's view of every placement the three cameras saw, but two.
  int all_three = 0;
  std::vector<TargetView> views;
  for (const auto& p : sim.placements) {
    const bool three = p.cameras.size() == 3 && all_three++ >= 2;
    for (const auto& v : sim.input.views)
      if (v.placement == p.truth.placement && !(three && v.camera == "cam1")) views.push_back(v);
  }
  ASSERT_GE(all_three, 6) << "the rig should see some placements with all three cameras";
  sim.input.views = views;
  LineSolveOptions pw;
  pw.scheme = LineScheme::PairwiseToBase;
  const ExtrinsicsSolution joint = solveLine(sim.input), pair = solveLine(sim.input, pw);
  for (size_t c = 1; c < 3; ++c) {
    const double sj = joint.cameras[c].sigma_translation_mm.norm();
    const double sp = pair.cameras[c].sigma_translation_mm.norm();
    const auto ej = errorOf(joint, sim, joint.cameras[c].camera);
    const auto ep = errorOf(pair, sim, pair.cameras[c].camera);
    std::printf("%s: joint %.4f mm (1 sigma %.4f), pair-wise %.4f mm (1 sigma %.4f)\n",
                joint.cameras[c].camera.c_str(), ej.translation_mm, sj, ep.translation_mm, sp);
    EXPECT_LT(sj, 0.9 * sp);
    EXPECT_LT(ej.translation_mm, 4 * sj);
  }
}

}  // namespace
}  // namespace spancal

namespace spancal {
namespace {

// The disc model's closed-form Jacobian (8 rim samples) against the pre-issue-23 Jets (16),
// on the same session in one run: the same minimum (extrinsics to < 2e-3" / 1e-5 mm — the
// closed-form path stops once the extrinsics have settled, line_bundle.cpp's Settled —, far
// below the 1σ of ~5" / 0.04 mm), the same σ0 and covariance; with exact intrinsics and with
// stated tolerances (the weighted passes).
TEST(LineSolver, AnalyticDiscJacobianGivesTheJetPathsSolution) {
  LineSimConfig cfg;
  cfg.noise_px = 0.02;
  cfg.placements = 20;
  const LineSimSession sim = simulateLineSession(cfg);
  for (const bool tolerances : {false, true}) {
    LineSolveInput in = sim.input;
    if (tolerances) {  // the coverage test's (docs/accuracy.md): fx fy cx cy 1 px, k1 0.005
      Eigen::Matrix<double, 10, 1> sd;
      sd << 1, 1, 1, 1, 0, 0.005, 0, 0, 0, 0;
      for (const auto& c : in.cameras)
        in.uncertainty.intrinsics[c.name] = sd.cwiseAbs2().asDiagonal();
      in.uncertainty.spacing_scale_sigma = 1e-4;
    }
    LineSolveOptions jets;
    jets.bundle.disc_jacobian = DiscJacobian::Jets;
    const LineSolveReport a = solveLineDetailed(in), b = solveLineDetailed(in, jets);
    const auto d = poseDifference(posesOf(a.adjusted).at("cam2"), posesOf(b.adjusted).at("cam2"));
    const auto& ca = a.adjusted.cameras[1];
    const auto& cb = b.adjusted.cameras[1];
    std::printf(
        "%s: analytic vs Jets %.2e\" %.2e mm; sigma0 %.6f / %.6f px; 1sigma t %.5f / "
        "%.5f mm; passes %d / %d\n",
        tolerances ? "stated tolerances" : "exact intrinsics", d.rotation_arcsec, d.translation_mm,
        a.adjusted.sigma0_px, b.adjusted.sigma0_px, ca.sigma_translation_mm.norm(),
        cb.sigma_translation_mm.norm(), a.refined.passes, b.refined.passes);
    EXPECT_LT(d.rotation_arcsec, 2e-3);
    EXPECT_LT(d.translation_mm, 1e-5);
    EXPECT_NEAR(a.adjusted.sigma0_px, b.adjusted.sigma0_px, 1e-9);
    EXPECT_NEAR(ca.sigma_translation_mm.norm(), cb.sigma_translation_mm.norm(),
                1e-6 * cb.sigma_translation_mm.norm());
    EXPECT_NEAR(ca.sigma_rotation_arcsec.norm(), cb.sigma_rotation_arcsec.norm(),
                1e-6 * cb.sigma_rotation_arcsec.norm());
    EXPECT_EQ(a.refined.passes, b.refined.passes);
  }
}

}  // namespace
}  // namespace spancal
