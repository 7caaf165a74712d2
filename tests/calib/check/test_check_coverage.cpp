// The rig checks' false-alarm rate held to account (issue 21): N ≥ 300 checks of unmoved rigs,
// each against its own calibration (fresh noise on both, so the checks are independent), method R
// (rig_check.hpp) and method L (line_check.hpp). Asserted, each within a two-sided 99.9 % band
// derived from N:
//   - the false alarms ("moved" or "does not fit") at the default α: Binomial(N, α) — the check's
//     tests share α (Bonferroni), so the true rate is at most α; its band's lower end is 0 at
//     this N, so the tail tests below are what can fail low;
//   - per non-base camera, the mean change d² around its χ² mean (dof 6, method L: the
//     directions the check determines);
//   - per camera, how often the change test's and the fit test's statistic lies beyond its own
//     90 % point (χ² cdf, F cdf > 0.9): Binomial(N, 0.1), a tail the default α never sees.
// Synthetic centres (true area centroids plus Gaussian noise), no rendering.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "calib/check/chi_square.hpp"
#include "calib/check/line_check.hpp"
#include "calib/check/rig_check.hpp"
#include "calib/core/residual_scale.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/rod/rod_solver.hpp"
#include "support/coverage.hpp"

namespace spancal {
namespace {

using namespace spancal::testing;

constexpr int kChecks = 300;
constexpr double kTail = 0.9;  // the tail tests' point

// What the checks of one camera showed over the trials.
struct CameraTally {
  std::vector<double> d2;
  double dof = 0;       // Σ change_dof over the trials it was determined in
  int change_tail = 0;  // χ² cdf of d² > kTail
  int fit_tail = 0;     // F cdf of the fit ratio > kTail
  int fit_tests = 0;
  int change_tests = 0;
  double fit_ratio_sum = 0, fit_dof = 0;  // for the record: (s_check/s_committed)², its dof
  double ssr_sum = 0, fit_dof_sum = 0;    // for the record: Σ free-fit SSR / σ², Σ fit_dof
};

struct Tally {
  double sigma_px = 0;  // the noise added: SSR / σ² against the dof each check assigned
  int checks = 0, alarms = 0, cannot_tell = 0;
  std::map<std::string, CameraTally> cameras;

  void add(const RigCheck& c) {
    ++checks;
    alarms += c.verdict == CheckVerdict::Moved || c.verdict == CheckVerdict::DoesNotFit;
    cannot_tell += c.verdict == CheckVerdict::CannotTell;
    for (const auto& cc : c.cameras) {
      CameraTally& t = cameras[cc.camera];
      if (cc.fit_tested) {
        ++t.fit_tests;
        t.fit_ratio_sum += cc.fit_ratio;
        t.fit_dof = cc.fit_dof;
        t.fit_dof_sum += cc.fit_dof;
        t.ssr_sum += cc.free_rms_px * cc.free_rms_px * cc.points / (sigma_px * sigma_px);
        t.fit_tail += fisherCdf(cc.fit_ratio, cc.fit_dof, cc.fit_reference_dof) > kTail;
      }
      if (!cc.change_determined) continue;
      const double d2 = cc.mahalanobis * cc.mahalanobis;
      ++t.change_tests;
      t.d2.push_back(d2);
      t.dof += cc.change_dof;
      t.change_tail += chiSquareCdf(d2, cc.change_dof) > kTail;
    }
  }

  void expectHonest(const std::string& what, double alpha) const {
    ASSERT_EQ(checks, kChecks);
    EXPECT_EQ(cannot_tell, 0) << what;
    const Band fa = binomialBand(checks, alpha);
    printBand(what + " false alarms at α = " + std::to_string(alpha), alarms, fa, checks);
    EXPECT_TRUE(fa.contains(alarms)) << what << ": " << alarms << " false alarms in " << checks
                                     << " unmoved checks at α = " << alpha;
    for (const auto& [cam, t] : cameras) {
      if (t.change_tests > 0) {
        EXPECT_EQ(t.change_tests, checks) << what << ", " << cam;
        const Band b = chiSquareMeanBand(t.dof / t.change_tests, t.change_tests);
        const double m = meanOf(t.d2);
        printBand(what + ", " + cam + " mean change d² (dof " +
                      std::to_string(t.dof / t.change_tests) + ")",
                  m, b, t.change_tests);
        EXPECT_TRUE(b.contains(m)) << what << ", " << cam << ": mean d² " << m;
        const Band tail = binomialBand(t.change_tests, 1 - kTail);
        printBand(what + ", " + cam + " change tests beyond χ² 90 %", t.change_tail, tail,
                  t.change_tests);
        EXPECT_TRUE(tail.contains(t.change_tail)) << what << ", " << cam;
      }
      EXPECT_EQ(t.fit_tests, checks) << what << ", " << cam << ": fit test not made";
      std::printf("coverage: %s, %s mean fit ratio (s_check/s_committed)² = %.3f (dof %.1f)\n",
                  what.c_str(), cam.c_str(), t.fit_ratio_sum / t.fit_tests, t.fit_dof);
      std::printf("coverage: %s, %s mean free-fit SSR/σ² = %.2f, mean fit dof = %.2f\n",
                  what.c_str(), cam.c_str(), t.ssr_sum / t.fit_tests, t.fit_dof_sum / t.fit_tests);
      const Band tail = binomialBand(t.fit_tests, 1 - kTail);
      printBand(what + ", " + cam + " fit tests beyond F 90 %", t.fit_tail, tail, t.fit_tests);
      // Found by this test (issue 21, docs/accuracy.md "Coverage tests"): a camera's dof is its
      // residual count less its hat-matrix leverage, not a share of the placement's pose in
      // proportion to its points (method L, one bar per pair: 28 / 14.5, not 34 / 12).
      EXPECT_TRUE(tail.contains(t.fit_tail))
          << what << ", " << cam << ": " << t.fit_tail << " of " << t.fit_tests
          << " fit tests beyond the F 90 % point, outside [" << tail.lo << ", " << tail.hi
          << "]: the fit test's dof per camera (see the comment above)";
    }
  }
};

// Views of the placements in [first, first + count), with fresh noise.
template <class Views>
Views pick(const Views& all, int first, int count, double sigma_px, std::mt19937_64& rng) {
  Views out;
  for (const auto& v : all)
    if (v.placement >= first && v.placement < first + count) out.push_back(v);
  addCentreNoise(out, sigma_px, rng);
  return out;
}

TEST(CheckCoverage, RodCheckOfUnmovedRigs) {
  // 3 cameras along a 3-group rod, calibrated on 5 placements; one-placement checks, cycling
  // over 3 further placements. Noise of test_rig_check (the detector on rendered images).
  // Centres, solver and check on the projected-centre model: the statistics are the same
  // (only the measurement function differs), 6× faster than the area centroids' model.
  constexpr double kNoisePx = 0.005;
  constexpr int kCalibration = 5, kCheckPlacements = 3;
  constexpr CentreModel kModel = CentreModel::ProjectedCentre;
  RodSimOptions o;
  o.cameras = 3;
  o.placements = kCalibration + kCheckPlacements;
  o.seed = 61;
  RodSimulation sim = simulateRodRig(o);
  simulateRodObservations(sim.input, sim.truth, kModel, 0, 0);
  RodSolveOptions so;
  so.centre_model = kModel;
  RigCheckOptions opt;  // the default α
  opt.centre_model = kModel;
  std::mt19937_64 rng(6101);
  Tally tally;
  tally.sigma_px = kNoisePx;
  for (int t = 0; t < kChecks; ++t) {
    RodInput calib = sim.input, check = sim.input;
    calib.views = pick(sim.input.views, 0, kCalibration, kNoisePx, rng);
    check.views = pick(sim.input.views, kCalibration + t % kCheckPlacements, 1, kNoisePx, rng);
    ExtrinsicsSolution committed = solveRodJoint(calib, so).extrinsics;
    setCameraResidualScales(committed);  // as extrinsics.json carries it
    tally.add(
        checkRodRig(check, std::vector<double>(check.views.size(), kNoisePx), committed, opt));
  }
  tally.expectHonest("R check", opt.false_alarm_rate);
}

TEST(CheckCoverage, LineCheckOfUnmovedRigs) {
  // The paper's rig with a third camera, calibrated on 8 placements (cam1-cam2 and cam1-cam3
  // in turn); checks of one placement per pair, cycling over 3 such pairs of placements.
  constexpr double kNoisePx = 0.005;
  constexpr int kCalibration = 8, kCheckPairs = 3;
  LineSimConfig cfg;
  cfg.cameras = paperRig(true);
  cfg.target.camera_ranges["cam3"] = {11, 20};
  cfg.placements = kCalibration + 2 * kCheckPairs;
  cfg.evaluation_placements = 0;
  cfg.noise_px = 0;
  cfg.seed = 62;
  const LineSimSession sim = simulateLineSession(cfg);
  const RigCheckOptions opt;
  LineSolveOptions so;
  so.base_camera = "cam1";
  std::mt19937_64 rng(6201);
  Tally tally;
  tally.sigma_px = kNoisePx;
  for (int t = 0; t < kChecks; ++t) {
    LineSolveInput calib = sim.input, check = sim.input;
    calib.views = pick(sim.input.views, 0, kCalibration, kNoisePx, rng);
    check.views = pick(sim.input.views, kCalibration + 2 * (t % kCheckPairs), 2, kNoisePx, rng);
    ExtrinsicsSolution committed = solveLine(calib, so);
    setCameraResidualScales(committed);
    tally.add(checkLineRig(check, committed, opt));
  }
  tally.expectHonest("L check", opt.false_alarm_rate);
}

}  // namespace
}  // namespace spancal
