// Method R with free views of the plate per camera (issue 24; calib/rod/rod_solver.hpp): the
// joint adjustment estimates each such camera's intrinsics from its free views and the
// placements together, about the given values when they carry a 1σ, from the free views alone
// when they do not (nominal intrinsics only).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>

#include "calib/core/error.hpp"
#include "calib/rod/rod_gate.hpp"
#include "tests/calib/rod/rod_test_util.hpp"

namespace spancal {
namespace {

constexpr CentreModel kModel = CentreModel::ProjectedCentre;  // cheap: the model is not the point

// The paper's rig, 5 placements, with `free` free views per camera, observed at `noise_px`.
RodSimulation makeFreeViewCase(int free, uint64_t seed, double noise_px,
                               CentreModel model = kModel) {
  RodSimOptions o;
  o.cameras = 2;
  o.placements = 5;
  o.seed = seed;
  RodSimulation sim = simulateRodRig(o);
  FreeViewSimOptions fo;
  fo.per_camera = free;
  fo.seed = seed * 31 + 7;
  simulateFreeViews(sim, fo);
  simulateRodObservations(sim.input, sim.truth, model, noise_px, seed * 7919 + 1);
  return sim;
}

RodSolveOptions options() {
  RodSolveOptions o;
  o.centre_model = kModel;
  return o;
}

// The study tolerances' intrinsics part drawn once per camera: intrinsics off by 1σ of a good
// separate calibration, that 1σ stated.
void drawStatedIntrinsics(RodInput& in, uint64_t seed) {
  stateStudyTolerances(in);
  in.uncertainty.group_offset_sigma_mm.clear();
  in.uncertainty.plate_scale_sigma = 0;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> N;
  for (size_t k = 0; k < in.cameras.size(); ++k) {
    CameraIntrinsics& K = in.cameras[k].intrinsics;
    const IntrinsicsCovariance& C = in.uncertainty.intrinsics[k];
    double* v[10] = {&K.fx,      &K.fy,      &K.cx,      &K.cy,      &K.skew,
                     &K.dist.k1, &K.dist.k2, &K.dist.p1, &K.dist.p2, &K.dist.k3};
    for (int i = 0; i < 10; ++i) *v[i] += std::sqrt(C(i, i)) * N(rng);
  }
}

double mahalanobis2(const RodSimulation& sim, const RodSolution& s, size_t k) {
  const auto e = cameraErrorVector(sim.truth.T_base_cam[k], s.extrinsics.cameras[k].T_base_cam);
  return e.dot(s.extrinsics.cameras[k].covariance.ldlt().solve(e));
}

TEST(RodFreeViews, NominalIntrinsicsAreEstimatedFromTheFreeViews) {
  const RodSimulation sim = makeFreeViewCase(15, 3, 0.05);
  RodInput in = sim.input;
  for (auto& c : in.cameras) c.intrinsics = nominalIntrinsics(c.intrinsics, 0.02);
  const RodSolution s = solveRodJoint(in, options());
  for (size_t k = 0; k < 2; ++k) {
    const CameraIntrinsics& got = s.refined.intrinsics[k];
    const CameraIntrinsics& truth = sim.input.cameras[k].intrinsics;
    const IntrinsicsCovariance& C = s.extrinsics.cameras[k].intrinsics_covariance;
    SCOPED_TRACE("camera " + in.cameras[k].name);
    // Within 4σ of the truth, each σ well below the nominal values' error (2 % of f, 0.5 px
    // or more of centre, all of k1): the free views told them.
    const double err[4] = {got.fx - truth.fx, got.cx - truth.cx, got.cy - truth.cy,
                           got.dist.k1 - truth.dist.k1};
    const int at[4] = {0, 2, 3, 5};
    for (int i = 0; i < 4; ++i) {
      const double sigma = std::sqrt(C(at[i], at[i]));
      EXPECT_GT(sigma, 0) << "component " << at[i];
      EXPECT_LT(std::abs(err[i]), 4 * sigma) << "component " << at[i];
    }
    EXPECT_LT(std::sqrt(C(0, 0)), 0.5);
    EXPECT_LT(std::sqrt(C(5, 5)), 0.002);
    EXPECT_TRUE(s.extrinsics.cameras[k].intrinsics_refined);
    EXPECT_EQ(s.extrinsics.cameras[k].intrinsics_shift_sigma[0], 0);  // no prior to shift from
  }
  EXPECT_LT(mahalanobis2(sim, s, 1), 22.46);  // χ²(6) 99.9 %
  EXPECT_NEAR(s.extrinsics.sigma0_px, 0.05, 0.005);
  EXPECT_EQ(s.parameters.T_cam_target_free.size(), 30u);
  // The free views' noise reaches the extrinsics through the intrinsics: the budget says so.
  EXPECT_GT(s.budget.at(0).intrinsics_arcsec, 0);
  EXPECT_GT(s.budget.at(0).noise_arcsec, 0);
}

TEST(RodFreeViews, FreeViewsTightenStatedIntrinsics) {
  // Intrinsics off by their stated 1σ, refined about the given values from the placements alone,
  // against the same with 15 free views per camera: pooled over 10 sessions (here 65″ against
  // 37″ RMS, the exact inputs 19″ — the paper's set-up at 0.05 px).
  double ss_stated = 0, ss_free = 0, ss_exact = 0;
  const int n = 10;
  for (uint64_t seed = 1; seed <= n; ++seed) {
    const RodSimulation sim = makeFreeViewCase(15, seed, 0.05);
    RodInput exact = sim.input;
    exact.free_views.clear();
    RodInput stated = sim.input;
    drawStatedIntrinsics(stated, seed * 101);
    RodInput stated_free = stated;
    stated.free_views.clear();
    auto rot2 = [&](const RodInput& in) {
      const PoseDifference d = cameraError(sim, solveRodJoint(in, options()).extrinsics, 1);
      return d.rotation_arcsec * d.rotation_arcsec;
    };
    ss_exact += rot2(exact), ss_stated += rot2(stated), ss_free += rot2(stated_free);
  }
  std::printf(
      "RMS rotation error, %d sessions: exact %.2f″, stated %.2f″, stated + 15 free %.2f″\n", n,
      std::sqrt(ss_exact / n), std::sqrt(ss_stated / n), std::sqrt(ss_free / n));
  EXPECT_LT(ss_free, 0.6 * ss_stated);
}

// Noise of its own on every circle, N(0, σ_i²) with σ_i spread over 0.03-0.15 px, and that σ_i
// as the detector's prediction (sigma_px): the near and far discs of a tilted plate.
void heteroscedasticNoise(RodSimulation& sim, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.03, 0.15);
  std::normal_distribution<double> N;
  auto noisy = [&](CircleObservations& cs) {
    for (auto& c : cs) {
      c.sigma_px = U(rng);
      c.centre_px += c.sigma_px * Eigen::Vector2d(N(rng), N(rng));
    }
  };
  for (auto& v : sim.input.views) noisy(v.circles);
  for (auto& f : sim.input.free_views) noisy(f.circles);
}

TEST(RodFreeViews, OneSigmaMatchesTheScatterTwoSided) {
  // Predicted 1σ against the observed error over many sessions, both ways: the mean of e^T Σ⁻¹ e
  // over 40 sessions is 6 ± 0.6 (χ²(6) / 40: sd √(12/40) ≈ 0.55) when the covariance is right.
  // Each circle with its own noise and the detector's σ for it: the adjustment weighs them by it.
  double m2 = 0;
  const int n = 40;
  for (int seed = 1; seed <= n; ++seed) {
    RodSimulation sim = makeFreeViewCase(8, static_cast<uint64_t>(seed) + 100, 0.0);
    heteroscedasticNoise(sim, static_cast<uint64_t>(seed) * 13 + 5);
    RodInput in = sim.input;
    for (auto& c : in.cameras) c.intrinsics = nominalIntrinsics(c.intrinsics, 0.02);
    m2 += mahalanobis2(sim, solveRodJoint(in, options()), 1);
  }
  m2 /= n;
  std::printf("mean e^T Σ⁻¹ e over %d sessions: %.2f (6 expected)\n", n, m2);
  EXPECT_GT(m2, 6 * 0.6);
  EXPECT_LT(m2, 6 * 1.6);
}

TEST(RodFreeViews, RefusalsNameTheCameraAndView) {
  const RodSimulation sim = makeFreeViewCase(4, 2, 0.05);
  auto refused = [&](RodInput in, const std::string& words) {
    try {
      solveRodJoint(in, options());
      ADD_FAILURE() << "accepted; expected: " << words;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  RodInput in = sim.input;
  in.free_views[1].camera = "cam9";
  refused(in, "camera cam9, free view 2: unknown camera");
  in = sim.input;
  in.free_views[2].index = in.free_views[1].index;
  refused(in, "two free views with the same number");
  in = sim.input;
  in.free_views[0].circles[3].centre_px.x() = std::nan("");
  refused(in, "camera cam1, free view 1: circle");
  in = sim.input;
  in.free_views[0].circles.resize(3);
  refused(in, "camera cam1, free view 1: 3 circles");
  // Two free views are too few to calibrate from when no 1σ says how good the given values are.
  in = sim.input;
  in.free_views.erase(in.free_views.begin() + 2, in.free_views.begin() + 4);
  refused(in, "camera cam1: 2 free views and intrinsics without a stated 1σ");
  // With the 1σ stated, two free views are welcome: they refine about the given values.
  drawStatedIntrinsics(in, 5);
  EXPECT_NO_THROW(solveRodJoint(in, options()));
}

TEST(RodFreeViews, HeldIntrinsicsIgnoreTheFreeViews) {
  // refine_intrinsics = false: the intrinsics stay as given; the free views then tell nothing
  // about the extrinsics (only their own poses), so the solution equals the one without them.
  const RodSimulation sim = makeFreeViewCase(5, 4, 0.05);
  RodInput with = sim.input;
  drawStatedIntrinsics(with, 9);
  RodInput without = with;
  without.free_views.clear();
  RodSolveOptions held = options();
  held.refine_intrinsics = false;
  const RodSolution a = solveRodJoint(with, held), b = solveRodJoint(without, held);
  const PoseDifference d =
      poseDifference(a.extrinsics.cameras[1].T_base_cam, b.extrinsics.cameras[1].T_base_cam);
  EXPECT_LT(d.rotation_arcsec, 0.01);
  EXPECT_LT(d.translation_mm, 1e-4);
  EXPECT_EQ(a.refined.intrinsics[1].fx, with.cameras[1].intrinsics.fx);
}

TEST(RodFreeViews, TheGateJudgesFreeViewsToo) {
  // The detector's σ on every circle (here the simulation's noise), so the gate judges; the
  // gate's model is the area centroid's.
  RodSimulation sim = makeFreeViewCase(10, 6, 0.05, CentreModel::AreaCentroid);
  for (auto& v : sim.input.views)
    for (auto& c : v.circles) c.sigma_px = 0.05;
  for (auto& f : sim.input.free_views)
    for (auto& c : f.circles) c.sigma_px = 0.05;
  RodGateOptions go;
  go.diagnose = false;
  {
    const RodSolution s = solveRodJoint(sim.input);
    const RodGate g = checkRodModelFit(sim.input, s, go);
    EXPECT_TRUE(g.pass) << g.message();
    // The residual scale is judged over every circle the adjustment fitted: the free views' share
    // of the dof counted, the predicted σ is the detector's.
    EXPECT_NEAR(g.predicted_sigma_px, 0.05, 0.003);
    EXPECT_NEAR(g.sigma0_px, 0.05, 0.005);
  }
  // Camera cam2's free view 14 (index 13) with the plate moved during the exposure: half its
  // circles 0.6 px off.
  RodInput moved = sim.input;
  FreeView& f = moved.free_views[13];
  ASSERT_EQ(f.camera, "cam2");
  for (size_t k = 0; k < f.circles.size(); k += 2) f.circles[k].centre_px.x() += 0.6;
  const RodGate g = checkRodModelFit(moved, solveRodJoint(moved), go);
  EXPECT_FALSE(g.pass);
  EXPECT_NE(g.message().find("camera cam2, free view 14"), std::string::npos) << g.message();
}

}  // namespace
}  // namespace spancal
