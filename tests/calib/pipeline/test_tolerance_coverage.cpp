// The 1σ with stated tolerances held to account (issue 21), both methods. The tolerances are
// stated as a session states them (SessionTolerances) and turned into the solver's priors by the
// pipeline's own readers (rodUncertaintyOf; lineUncertaintyOf, lineTargetOf), temperature
// included. Each trial draws the true inputs off their nominal values by their stated σ — the
// intrinsics of every camera, the rod's pin groups and the plate (method R), the bar (method L),
// and the temperature both expand with — so that the prior is honest, simulates the centres with
// the true inputs (true area centroids plus Gaussian noise) and solves with the nominal ones.
// The mean over N trials of each camera's eᵀ Σ⁻¹ e must lie in the 99.9 % interval of the mean
// of N χ²(6) draws.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"
#include "calib/pipeline/line_pipeline.hpp"
#include "calib/pipeline/rod_pipeline.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/rod/rod_solver.hpp"
#include "support/coverage.hpp"

namespace spancal {
namespace {

using namespace spancal::testing;

// The camera's intrinsics drawn off `nominal` by σ (camera.hpp order; σ = 0: exact).
CameraIntrinsics drawIntrinsics(const CameraIntrinsics& nominal, const std::array<double, 10>& s,
                                std::mt19937_64& rng) {
  std::normal_distribution<double> N;
  auto l = nominal.linearArray();
  auto d = nominal.dist.asArray();
  for (size_t i = 0; i < 5; ++i) {
    l[i] += s[i] * N(rng);
    d[i] += s[i + 5] * N(rng);
  }
  CameraIntrinsics c = nominal;
  c.fx = l[0], c.fy = l[1], c.cx = l[2], c.cy = l[3], c.skew = l[4];
  c.dist = Distortion::fromArray(d.data());
  return c;
}

Session sessionStating(Method m, const SessionTolerances& t, const std::vector<NamedCamera>& cams) {
  Session s;
  s.method = m;
  s.tolerances = t;
  for (const auto& c : cams) s.cameras.push_back({c.name, c.name + ".yaml", c.intrinsics});
  return s;
}

struct Tally {
  std::vector<std::vector<double>> d2;
  std::vector<double> ss_t, pred_t;
  explicit Tally(size_t cameras) : d2(cameras), ss_t(cameras, 0), pred_t(cameras, 0) {}

  void add(size_t k, const Pose& truth, const CameraExtrinsics& c) {
    const auto e = poseError(truth, c.T_base_cam);
    d2[k].push_back(mahalanobis2(e, c.covariance));
    ss_t[k] += e.tail<3>().squaredNorm();
    pred_t[k] += c.covariance.bottomRightCorner<3, 3>().trace();
  }

  void expectCovered(const std::string& what, const std::vector<std::string>& names) const {
    for (size_t k = 1; k < d2.size(); ++k) {
      const int n = static_cast<int>(d2[k].size());
      const Band band = chiSquareMeanBand(6, n);
      const double m = meanOf(d2[k]);
      printBand(what + ", " + names[k] + " mean d²", m, band, n);
      std::printf("coverage: %s, %s translation error RMS / predicted 1σ RMS = %.3f\n",
                  what.c_str(), names[k].c_str(), std::sqrt(ss_t[k] / pred_t[k]));
      EXPECT_TRUE(band.contains(m))
          << what << ", " << names[k] << ": mean Mahalanobis² " << m << " outside [" << band.lo
          << ", " << band.hi << "] of N = " << n << " χ²(6) draws";
    }
  }
};

TEST(ToleranceCoverage, MethodRThreeCamerasWithEveryToleranceStated) {
  // The study's tolerances (docs/accuracy.md, "Real-rig inputs") and a rod 3.5 K above its
  // reference temperature, known to 2 K (a 1σ of 0.054 / 0.108 mm on the 2340 / 4680 mm groups).
  SessionTolerances tol;
  tol.given = true;
  tol.intrinsics_sigma = {0.3, 0.3, 0.3, 0.3, 0, 0.001, 0, 0.0002, 0.0002, 0};
  tol.rod_offset_sigma_mm = 0.02;
  tol.plate_scale_sigma = 1e-4;
  tol.temperature_difference_k = 3.5;
  tol.temperature_sigma_k = 2;
  constexpr double kNoisePx = 0.05;
  constexpr int kTrials = 40;

  RodSimOptions o;
  o.cameras = 3;
  o.placements = 5;
  o.seed = 71;
  const RodSimulation sim = simulateRodRig(o);  // nominal inputs at the reference temperature
  RodInput given = sim.input;                   // what the solver is told
  given.uncertainty = rodUncertaintyOf(sessionStating(Method::R, tol, given.cameras), given);
  ASSERT_EQ(given.uncertainty.intrinsics.size(), 3u);
  std::printf("R priors: offsets 1σ %.4f / %.4f mm, plate scale 1σ %.2e\n",
              given.uncertainty.group_offset_sigma_mm[1],
              given.uncertainty.group_offset_sigma_mm[2], given.uncertainty.plate_scale_sigma);

  std::mt19937_64 rng(7101);
  std::normal_distribution<double> N;
  Tally tally(3);
  for (int t = 0; t < kTrials; ++t) {
    RodInput truth = sim.input;
    for (auto& c : truth.cameras)
      c.intrinsics = drawIntrinsics(c.intrinsics, tol.intrinsics_sigma, rng);
    const double dT = tol.temperature_difference_k + tol.temperature_sigma_k * N(rng);
    for (size_t g = 1; g < truth.rod.group_offsets_mm.size(); ++g)
      truth.rod.group_offsets_mm[g] =
          truth.rod.group_offsets_mm[g] * (1 + tol.rod_expansion_per_k * dT) +
          tol.rod_offset_sigma_mm * N(rng);
    const double scale =
        (1 + tol.plate_expansion_per_k * dT) * (1 + tol.plate_scale_sigma * N(rng));
    CircleGridTargetConfig& g = truth.target;
    for (double* v : {&g.pitch_x_mm, &g.pitch_y_mm, &g.large_diameter_mm, &g.normal_diameter_mm,
                      &g.small_diameter_mm, &g.plate_margin_mm})
      *v *= scale;
    simulateRodObservations(truth, sim.truth, CentreModel::AreaCentroid, kNoisePx, 7200 + t);
    RodInput in = given;
    in.views = truth.views;
    const ExtrinsicsSolution s = solveRodJoint(in).extrinsics;
    for (size_t k = 1; k < 3; ++k) tally.add(k, sim.truth.T_base_cam[k], s.cameras[k]);
  }
  tally.expectCovered("R with stated tolerances", {"cam1", "cam2", "cam3"});
}

// One view of a placement with the true bar and intrinsics: the area centroid of each disc the
// noiseless simulation observed (the same ids), plus noise.
TargetView observeBar(const TargetView& seen, const LineSimPlacement& pl, const LineSimCamera& cam,
                      const CameraIntrinsics& K, const BarTarget& bar, double sigma_px,
                      std::mt19937_64& rng) {
  std::normal_distribution<double> N(0, sigma_px);
  const Pose T_cam_base = cam.T_base_cam.inverse();
  const Eigen::Vector3d n_cam = T_cam_base.linear() * pl.plane_normal;
  TargetView v = seen;
  for (auto& c : v.circles) {
    const Eigen::Vector3d p = T_cam_base * pl.truth.point(bar.position(c.id));
    c.centre_px =
        discAreaCentroid(K, p, n_cam, 0.5 * bar.diameter(c.id)) + Eigen::Vector2d(N(rng), N(rng));
  }
  return v;
}

TEST(ToleranceCoverage, MethodLThreeCamerasWithEveryToleranceStated) {
  // test_line_tolerances' intrinsics tolerances, the display's pitch 1e-4, and a bar 2 K above
  // its reference temperature, known to 1 K.
  SessionTolerances tol;
  tol.given = true;
  tol.intrinsics_sigma = {1.0, 1.0, 1.0, 1.0, 0, 0.005, 0, 0, 0, 0};
  tol.bar_scale_sigma = 1e-4;
  tol.temperature_difference_k = 2;
  tol.temperature_sigma_k = 1;
  constexpr double kNoisePx = 0.02;
  // This test found LM stopping at its iteration cap 1–2σ short of the minimum (mean d² 7.70 /
  // 7.45; line_bundle.cpp now uses dogleg, docs/accuracy.md "Coverage tests"); N = 100 keeps
  // it able to see a 1σ ~10 % off (N = 40 passed with the fault).
  constexpr int kTrials = 100;

  LineSimConfig cfg;
  cfg.cameras = paperRig(true);
  cfg.target.camera_ranges["cam3"] = {11, 20};
  cfg.placements = 16;
  cfg.evaluation_placements = 0;
  cfg.noise_px = 0;
  cfg.seed = 72;
  const LineSimSession sim = simulateLineSession(cfg);  // nominal bar at its reference temperature
  const Session session = sessionStating(Method::L, tol, sim.input.cameras);
  Session with_bar = session;
  with_bar.bar = sim.input.target;
  LineSolveInput given = sim.input;
  given.target = lineTargetOf(with_bar);
  given.uncertainty = lineUncertaintyOf(session);
  ASSERT_EQ(given.uncertainty.intrinsics.size(), 3u);
  std::printf("L priors: bar scale 1σ %.2e, stretch %.3e\n", given.uncertainty.spacing_scale_sigma,
              given.target.spacing_mm / sim.input.target.spacing_mm - 1);

  std::mt19937_64 rng(7201);
  std::normal_distribution<double> N;
  Tally tally(3);
  std::vector<std::string> names;
  for (const auto& c : sim.truth) names.push_back(c.name);
  for (int t = 0; t < kTrials; ++t) {
    std::map<std::string, CameraIntrinsics> K;
    for (const auto& c : sim.truth)
      K[c.name] = drawIntrinsics(c.intrinsics, tol.intrinsics_sigma, rng);
    const double dT = tol.temperature_difference_k + tol.temperature_sigma_k * N(rng);
    const double scale = (1 + tol.bar_expansion_per_k * dT) * (1 + tol.bar_scale_sigma * N(rng));
    BarTargetConfig b = sim.input.target;
    for (double* v : {&b.spacing_mm, &b.diameter_mm, &b.marker_diameter_mm}) *v *= scale;
    const BarTarget bar(b);
    LineSolveInput in = given;
    for (auto& v : in.views)
      for (size_t k = 0; k < sim.truth.size(); ++k)
        if (sim.truth[k].name == v.camera)
          v = observeBar(v, sim.placements[static_cast<size_t>(v.placement)], sim.truth[k],
                         K.at(v.camera), bar, kNoisePx, rng);
    const ExtrinsicsSolution s = solveLine(in);
    ASSERT_EQ(s.method, "L-bundle");
    for (size_t k = 1; k < 3; ++k) {
      ASSERT_EQ(s.cameras[k].camera, names[k]);
      tally.add(k, sim.truth[k].T_base_cam, s.cameras[k]);
    }
  }
  tally.expectCovered("L with stated tolerances", names);
}

}  // namespace
}  // namespace spancal
