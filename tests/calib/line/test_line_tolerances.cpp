// Method L with inputs that carry a stated 1σ (issue 12; line_bundle.hpp, line_gate.hpp), on
// rendered images of the paper's rig with the bar placed by hand: the refined fit and its
// covariance, and the model-fit gate refusing the intrinsics files of the two cameras swapped
// and a bar spacing typed wrong, by name, while the correct session passes. (Rigs unlike the
// paper's and every mistake of issue 24: tests/calib/pipeline/test_line_gate_rigs.cpp.)
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>

#include "calib/line/line_detector.hpp"
#include "calib/line/line_gate.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"

namespace spancal {
namespace {

struct Session {
  LineSimSession sim;
  LineSolveInput input;  // detections, intrinsics with their stated 1σ
};

// fx fy cx cy 1 px, k1 0.005 (skew, k2 held); the display's pitch 1e-4.
void stateTolerances(LineSolveInput& in) {
  IntrinsicsCovariance C = IntrinsicsCovariance::Zero();
  const double s[10] = {1.0, 1.0, 1.0, 1.0, 0, 0.005, 0, 0, 0, 0};
  for (int i = 0; i < 10; ++i) C(i, i) = s[i] * s[i];
  for (const auto& c : in.cameras) in.uncertainty.intrinsics[c.name] = C;
  in.uncertainty.spacing_scale_sigma = 1e-4;
}

const Session& rendered() {
  static const Session s = [] {
    LineSimConfig cfg;
    cfg.placements = 8;
    cfg.evaluation_placements = 0;
    cfg.free.enabled = true;
    cfg.render = true;
    cfg.render_options = RenderOptions{4, 0.7, 2.0, 8, 1, 0, 0};
    cfg.seed = 11;
    Session out;
    out.sim = simulateLineSession(cfg);
    const BarTarget target(out.sim.input.target);
    out.input = out.sim.input;
    out.input.views.clear();
    for (const auto& im : out.sim.images)
      for (const auto& c : out.sim.input.cameras)
        if (c.name == im.camera)
          out.input.views.push_back(
              detectBar(im.image, target, c.intrinsics, im.camera, im.placement).view);
    stateTolerances(out.input);
    return out;
  }();
  return s;
}

bool names(const LineGate& g, const std::string& what) {
  for (const auto& f : g.findings)
    if (f.what == what) return true;
  return false;
}

TEST(LineTolerances, CorrectSessionRefinesWithinItsPriorsAndPasses) {
  const Session& s = rendered();
  const LineSolveReport r = solveLineDetailed(s.input);
  const LineGate g = checkLineModelFit(s.input, r);
  for (const auto& c : g.cameras)
    std::printf("%s: σ0 %.4f px, %.2f× the detector's σ, size %+.3f %%\n", c.camera.c_str(),
                c.sigma0_px, c.chi2_ratio, 100 * c.size_error);
  EXPECT_TRUE(g.pass) << g.message();
  ASSERT_EQ(r.budget.size(), 1u);
  const ErrorBudget& b = r.budget[0];
  std::printf("budget cam2: noise %.4f, intrinsics %.4f, spacing %.4f, total %.4f mm\n", b.noise_mm,
              b.intrinsics_mm, b.target_mm, b.total_mm);
  EXPECT_GT(b.intrinsics_mm, 0);
  EXPECT_GT(b.target_mm, 0);
  EXPECT_NEAR(
      b.total_mm * b.total_mm,
      b.noise_mm * b.noise_mm + b.intrinsics_mm * b.intrinsics_mm + b.target_mm * b.target_mm,
      1e-6 * b.total_mm * b.total_mm);
  // The residual scale the images were weighted with is the fit's own.
  EXPECT_NEAR(r.refined.residual_sigma_px / r.adjusted.sigma0_px, 1.0, 0.03);
  // The true extrinsics within the predicted covariance (χ²(6) at 99.9 %: 22.5).
  const Pose T = posesOf(r.adjusted).at("cam2"), truth = s.sim.truth[1].T_base_cam;
  const Eigen::AngleAxisd aa(T.rotation() * truth.rotation().transpose());
  Eigen::Matrix<double, 6, 1> e;
  e << aa.axis() * aa.angle(), T.translation() - truth.translation();
  EXPECT_LT(e.dot(r.adjusted.cameras[1].covariance.ldlt().solve(e)), 22.5);
  // Exact inputs (no uncertainty) are solved as before, with a noise-only budget.
  LineSolveInput exact = s.input;
  exact.uncertainty = {};
  const LineSolveReport x = solveLineDetailed(exact);
  ASSERT_EQ(x.budget.size(), 1u);
  EXPECT_EQ(x.budget[0].intrinsics_mm, 0);
  EXPECT_LT(x.budget[0].total_mm, b.total_mm);
}

TEST(LineTolerances, SwappedIntrinsicsFilesAreRefusedNamingTheCameras) {
  LineSolveInput in = rendered().input;
  std::swap(in.cameras[0].intrinsics, in.cameras[1].intrinsics);
  const LineGate g = checkLineModelFit(in, solveLineDetailed(in));
  EXPECT_FALSE(g.pass);
  EXPECT_TRUE(names(g, "camera cam1")) << g.message();
  EXPECT_TRUE(names(g, "camera cam2")) << g.message();
  EXPECT_NE(g.message().find("intrinsics"), std::string::npos) << g.message();
  // Named as exchanged (the paper's two cameras have one image size), and where the misfit sits:
  // with two cameras both off, over the whole scene, both named (not one placement's images).
  EXPECT_EQ(g.findings.front().what, "intrinsics files of cameras cam1 and cam2") << g.message();
  const std::string m = g.message();
  const size_t where = m.find("the misfit sits over the whole scene (cameras cam1");
  ASSERT_NE(where, std::string::npos) << m;
  EXPECT_NE(m.find("cam2", where), std::string::npos) << m;
}

TEST(LineTolerances, SpacingTypedWrongIsRefusedNamingTheBarSpacingByTheSizesAlongTheBar) {
  // 16.84 mm typed for the paper's 15.84 mm, the circle diameters right: the residuals cannot
  // show it (a uniform scale of the scene), the imaged circle sizes along the bar do (the
  // display's roll does not foreshorten them; line_gate.cpp).
  LineSolveInput in = rendered().input;
  in.target.spacing_mm = 16.84;
  const LineSolveReport r = solveLineDetailed(in);
  const LineGate g = checkLineModelFit(in, r);
  for (const auto& c : g.cameras)
    std::printf("%s: σ0 %.4f px, %.2f× the detector's σ, size %+.3f %%\n", c.camera.c_str(),
                c.sigma0_px, c.chi2_ratio, 100 * c.size_error);
  std::printf("spacing scale %.6f; %s\n", r.refined.spacing_scale, g.message().c_str());
  ASSERT_FALSE(g.pass);
  EXPECT_EQ(g.findings.front().what, "bar spacing") << g.message();
  // 16.84 / 15.84 − 1 = +6.3 %: the sizes say so, and the spacing that fits them is the true one.
  EXPECT_NEAR(g.size_error, 16.84 / 15.84 - 1, 0.005) << g.message();
  EXPECT_NE(g.findings.front().detail.find("a spacing of 15.8"), std::string::npos) << g.message();
  // Without the size check (max_size_error 0) nothing in the images shows it.
  LineGateOptions off;
  off.max_size_error = 0;
  EXPECT_TRUE(checkLineModelFit(in, r, off).pass);
}

}  // namespace
}  // namespace spancal
