// Method R solvers on synthetic rigs at the paper's set-up (calib/rod/rod_solver.hpp).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>

#include "calib/core/error.hpp"
#include "tests/calib/rod/rod_test_util.hpp"

namespace spancal {
namespace {

// e^T Σ^-1 e of camera k's error under the solver's covariance.
double mahalanobis2(const RodSimulation& sim, const ExtrinsicsSolution& s, size_t k) {
  const auto e = cameraErrorVector(sim.truth.T_base_cam[k], s.cameras[k].T_base_cam);
  return e.dot(s.cameras[k].covariance.ldlt().solve(e));
}

constexpr double kChi2_6_999 = 22.46;  // 99.9 % quantile of χ²(6)

TEST(RodSolver, PaperRigTwoCamerasFivePlacements) {
  const auto sim = makeRodCase(2, 5, 1, 0.05);
  // The simulated rig is the paper's: T_cam1_cam2 near eq. (9).
  EXPECT_LT((sim.truth.T_base_cam[1].translation() - Eigen::Vector3d(2447.85, 51.07, 43.65)).norm(),
            60.0);
  const auto sol = solveRodJoint(sim.input);
  EXPECT_EQ(sol.extrinsics.method, "R-joint");
  EXPECT_EQ(sol.extrinsics.base_camera, "cam1");
  ASSERT_EQ(sol.extrinsics.cameras.size(), 2u);
  EXPECT_TRUE(sol.extrinsics.cameras[0].T_base_cam.isApprox(Pose::Identity()));
  const auto e = cameraError(sim, sol.extrinsics, 1);
  std::printf(
      "joint, 5 placements, 0.05 px: %.2f arcsec, %.4f mm; 1σ (%.1f %.1f %.1f) arcsec, "
      "(%.3f %.3f %.3f) mm; σ0 %.4f px\n",
      e.rotation_arcsec, e.translation_mm, sol.extrinsics.cameras[1].sigma_rotation_arcsec.x(),
      sol.extrinsics.cameras[1].sigma_rotation_arcsec.y(),
      sol.extrinsics.cameras[1].sigma_rotation_arcsec.z(),
      sol.extrinsics.cameras[1].sigma_translation_mm.x(),
      sol.extrinsics.cameras[1].sigma_translation_mm.y(),
      sol.extrinsics.cameras[1].sigma_translation_mm.z(), sol.extrinsics.sigma0_px);
  EXPECT_LT(e.rotation_arcsec, 60);
  EXPECT_LT(e.translation_mm, 0.4);
  EXPECT_LT(mahalanobis2(sim, sol.extrinsics, 1), kChi2_6_999);
  EXPECT_NEAR(sol.extrinsics.sigma0_px, 0.05, 0.006);
  EXPECT_EQ(sol.extrinsics.views.size(), 10u);
  for (const auto& v : sol.extrinsics.views) EXPECT_LT(v.rms_px, 0.1);
  EXPECT_EQ(sol.parameters.T_base_rod.size(), 5u);
  EXPECT_GT(sol.extrinsics.dof, 0);
}

TEST(RodSolver, JointNeverWorseThanClosedForm) {
  // On the image data by construction (LM started from the closed form); against the truth
  // in the aggregate: Σ e^T Σ^-1 e over 8 rigs × 5 placements, Σ the joint's covariance.
  double m2_cf = 0, m2_joint = 0, ss_cf = 0, ss_joint = 0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    const auto sim = makeRodCase(2, 5, seed, 0.05);
    const auto cf = solveRodClosedForm(sim.input);
    const auto j = refineRodJoint(sim.input, cf);
    EXPECT_LE(j.extrinsics.sigma0_px, cf.extrinsics.sigma0_px + 1e-12) << "seed " << seed;
    const Matrix6d& C = j.extrinsics.cameras[1].covariance;
    const auto ecf =
        cameraErrorVector(sim.truth.T_base_cam[1], cf.extrinsics.cameras[1].T_base_cam);
    const auto ej = cameraErrorVector(sim.truth.T_base_cam[1], j.extrinsics.cameras[1].T_base_cam);
    m2_cf += ecf.dot(C.ldlt().solve(ecf));
    m2_joint += ej.dot(C.ldlt().solve(ej));
    ss_cf += ecf.tail<3>().squaredNorm();
    ss_joint += ej.tail<3>().squaredNorm();
  }
  std::printf(
      "8 rigs x 5 placements: mean Mahalanobis² closed form %.2f, joint %.2f; "
      "translation error RMS closed form %.4f mm, joint %.4f mm\n",
      m2_cf / 8, m2_joint / 8, std::sqrt(ss_cf / 8), std::sqrt(ss_joint / 8));
  EXPECT_LT(m2_joint, m2_cf);
  EXPECT_LT(ss_joint, ss_cf);
}

TEST(RodSolver, BiasModelRecoversTruthProjectedCentreIsBiased) {
  // Observations are the true area centroids with detector-level noise (0.005 px).
  const auto sim = makeRodCase(2, 3, 2, 0.005, CentreModel::AreaCentroid);
  RodSolveOptions corrected, plain;
  plain.centre_model = CentreModel::ProjectedCentre;
  const auto sc = solveRodJoint(sim.input, corrected);
  const auto sp = solveRodJoint(sim.input, plain);
  const auto ec = cameraError(sim, sc.extrinsics, 1), ep = cameraError(sim, sp.extrinsics, 1);
  std::printf(
      "0.005 px: corrected %.2f arcsec %.4f mm (σ0 %.4f px); uncorrected %.2f arcsec "
      "%.4f mm (σ0 %.4f px)\n",
      ec.rotation_arcsec, ec.translation_mm, sc.extrinsics.sigma0_px, ep.rotation_arcsec,
      ep.translation_mm, sp.extrinsics.sigma0_px);
  EXPECT_LT(mahalanobis2(sim, sc.extrinsics, 1), kChi2_6_999);
  EXPECT_NEAR(sc.extrinsics.sigma0_px, 0.005, 0.001);
  // The uncorrected model leaves the bias in the residual and in the result.
  EXPECT_GT(sp.extrinsics.sigma0_px, 3 * sc.extrinsics.sigma0_px);
  EXPECT_GT(ep.translation_mm, 3 * ec.translation_mm);
  EXPECT_GT(ep.rotation_arcsec, 3 * ec.rotation_arcsec);
}

TEST(RodSolver, ThreeCamerasAlongLongerRod) {
  const auto sim = makeRodCase(3, 4, 3, 0.05);
  EXPECT_NEAR(sim.truth.T_base_cam[2].translation().x(), 2 * 2440, 200);
  const auto cf = solveRodClosedForm(sim.input);
  const auto j = refineRodJoint(sim.input, cf);
  for (size_t k = 1; k < 3; ++k) {
    const auto e = cameraError(sim, j.extrinsics, k);
    std::printf("3 cameras, cam%zu: %.2f arcsec %.4f mm (closed form %.4f mm)\n", k + 1,
                e.rotation_arcsec, e.translation_mm,
                cameraError(sim, cf.extrinsics, k).translation_mm);
    EXPECT_LT(mahalanobis2(sim, j.extrinsics, k), kChi2_6_999) << "cam" << k + 1;
    EXPECT_LT(e.translation_mm, 1.0);
  }
  EXPECT_LE(j.extrinsics.sigma0_px, cf.extrinsics.sigma0_px + 1e-12);
}

TEST(RodSolver, ThirdCameraChainedThroughSecond) {
  // Placements 0, 1 show cam1 + cam2 only, placements 2, 3 cam2 + cam3 only: cam3 never
  // shares a placement with the base and is reached through cam2.
  auto sim = makeRodCase(3, 4, 4, 0.05);
  std::vector<TargetView> kept;
  for (const auto& v : sim.input.views)
    if ((v.placement < 2) ? v.camera != "cam3" : v.camera != "cam1") kept.push_back(v);
  sim.input.views = kept;
  const auto cf = solveRodClosedForm(sim.input);
  const auto j = refineRodJoint(sim.input, cf);
  for (size_t k = 1; k < 3; ++k) {
    EXPECT_LT(cameraError(sim, cf.extrinsics, k).translation_mm, 3.0) << "cam" << k + 1;
    EXPECT_LT(mahalanobis2(sim, j.extrinsics, k), kChi2_6_999) << "cam" << k + 1;
  }
}

TEST(RodSolver, CovarianceAgreesWithMonteCarlo) {
  // One rig, 2 placements, 30 noise draws: the mean of e^T Σ^-1 e is 6 when Σ is right.
  const int trials = 30;
  double mean_m2 = 0, ss_t = 0, pred_t = 0;
  for (int k = 0; k < trials; ++k) {
    RodSimOptions o;
    o.placements = 2;
    o.seed = 5;
    RodSimulation sim = simulateRodRig(o);
    simulateRodObservations(sim.input, sim.truth, CentreModel::AreaCentroid, 0.05, 1000 + k);
    const auto s = solveRodJoint(sim.input);
    mean_m2 += mahalanobis2(sim, s.extrinsics, 1) / trials;
    const auto e = cameraErrorVector(sim.truth.T_base_cam[1], s.extrinsics.cameras[1].T_base_cam);
    ss_t += e.tail<3>().squaredNorm() / trials;
    pred_t += s.extrinsics.cameras[1].covariance.bottomRightCorner<3, 3>().trace() / trials;
  }
  std::printf(
      "Monte Carlo (%d trials): mean Mahalanobis² %.2f (expect 6), translation error "
      "RMS %.4f mm vs predicted %.4f mm\n",
      trials, mean_m2, std::sqrt(ss_t), std::sqrt(pred_t));
  EXPECT_GT(mean_m2, 6 * 0.6);
  EXPECT_LT(mean_m2, 6 * 1.5);
  EXPECT_NEAR(std::sqrt(ss_t / pred_t), 1.0, 0.35);
}

TEST(RodSolver, HuberLossResistsAnOutlier) {
  auto sim = makeRodCase(2, 2, 6, 0.05);
  sim.input.views[1].circles[10].centre_px.x() += 8.0;  // one wrong centre in cam2
  RodSolveOptions robust;
  robust.huber_px = 0.15;
  const auto sr = solveRodJoint(sim.input, robust);
  const auto sl = solveRodJoint(sim.input);
  const auto er = cameraError(sim, sr.extrinsics, 1), el = cameraError(sim, sl.extrinsics, 1);
  std::printf("one 8 px outlier: Huber %.2f arcsec %.4f mm, least squares %.2f arcsec %.4f mm\n",
              er.rotation_arcsec, er.translation_mm, el.rotation_arcsec, el.translation_mm);
  EXPECT_LT(er.rotation_arcsec, el.rotation_arcsec);
}

TEST(RodSolver, OnePlacementJointEqualsClosedForm) {
  const auto sim = makeRodCase(2, 1, 7, 0.05);
  const ExtrinsicsSolution joint = solveRodJoint(sim.input).extrinsics;
  const ExtrinsicsSolution cf = solveRodClosedForm(sim.input).extrinsics;
  EXPECT_EQ(joint.method, "R-joint");
  EXPECT_EQ(cf.method, "R-closed-form");
  // With one placement the joint fit is two independent pose fits: the same as the closed form.
  EXPECT_LT(poseDifference(joint.cameras[1].T_base_cam, cf.cameras[1].T_base_cam).translation_mm,
            1e-4);
}

// Degenerate input: refused with the camera / placement named.
void expectError(const RodInput& in, const std::string& fragment) {
  try {
    solveRodJoint(in);
    ADD_FAILURE() << "no error; expected one mentioning '" << fragment << "'";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_TRUE(dynamic_cast<const SolveError*>(&e) || dynamic_cast<const InputError*>(&e));
  }
}

TEST(RodSolver, RefusesDegenerateInput) {
  const auto sim = makeRodCase(3, 2, 8, 0.05);
  {
    RodInput in = sim.input;  // camera with no views
    std::erase_if(in.views, [](const TargetView& v) { return v.camera == "cam3"; });
    expectError(in, "camera cam3 has no views");
  }
  {
    RodInput in = sim.input;  // too few circles
    in.views[3].circles.resize(3);
    expectError(in, "camera " + in.views[3].camera + ", placement " +
                        std::to_string(in.views[3].placement + 1) + ": 3 circles");
  }
  {
    RodInput in = sim.input;  // cam3 seen only in placement 1, where the base is absent
    std::erase_if(in.views, [](const TargetView& v) {
      return (v.camera == "cam3" && v.placement == 0) || (v.camera != "cam3" && v.placement == 1);
    });
    expectError(in, "camera cam3 shares no placement chain with the base camera cam1");
  }
  {
    RodInput in = sim.input;  // non-finite centre
    in.views[2].circles[5].centre_px.y() = std::nan("");
    expectError(in, "non-finite");
  }
  {
    RodInput in = sim.input;  // wrong group
    in.views[0].group = 1;
    expectError(in, "camera cam1, placement 1: view on group 1");
  }
  {
    RodInput in = sim.input;
    in.views[0].circles[0].id = 999;
    expectError(in, "circle id 999");
  }
}

}  // namespace
}  // namespace spancal

namespace spancal {
namespace {

TEST(RodSolver, CramerRaoBoundMatchesSolverCovarianceScale) {
  const auto sim = makeRodCase(2, 3, 9, 0.05);
  const auto sol = solveRodJoint(sim.input);
  const auto crb = rodCramerRaoBound(sim.input, sim.truth, 0.05);
  ASSERT_EQ(crb.size(), 2u);
  EXPECT_EQ(crb[0].norm(), 0.0);  // base camera
  // At σ0 ≈ σ and parameters near the truth the solver's covariance is the bound.
  const double ratio = sol.extrinsics.cameras[1].covariance.trace() / crb[1].trace();
  const double expect = std::pow(sol.extrinsics.sigma0_px / 0.05, 2);
  EXPECT_NEAR(ratio / expect, 1.0, 0.02);
  // The bound scales with σ².
  const auto crb2 = rodCramerRaoBound(sim.input, sim.truth, 0.1);
  EXPECT_NEAR(crb2[1].trace() / crb[1].trace(), 4.0, 1e-9);
}

}  // namespace
}  // namespace spancal
