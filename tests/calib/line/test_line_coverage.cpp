// Method L's 1σ held to account (issue 21): Monte Carlo over the detection noise of the bar's
// centres. The mean over N trials of each camera's eᵀ Σ⁻¹ e (e its error against the truth, Σ
// the adjusted solution's own covariance) must lie in the 99.9 % interval of the mean of N χ²(6)
// draws, so that an inflated 1σ fails as surely as a small one. Synthetic centres (the true area
// centroids of the bar's discs plus Gaussian noise), no rendering; the default solver (joint
// bundle adjustment with the area-centroid model).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "calib/io/result_record.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"
#include "support/coverage.hpp"

namespace spancal {
namespace {

using namespace spancal::testing;

// The noise of study_line (docs/accuracy.md, "Method L"): a detector on real images.
constexpr double kNoisePx = 0.02;

LineSimSession noiseless(LineSimConfig cfg) {
  cfg.noise_px = 0;
  cfg.evaluation_placements = 0;
  return simulateLineSession(cfg);
}

void expectCovered(const LineSimSession& sim, int trials, uint64_t seed, const std::string& what) {
  const size_t n = sim.truth.size();
  std::vector<std::vector<double>> d2(n);
  std::vector<double> ss_t(n, 0), pred_t(n, 0);
  std::mt19937_64 rng(seed);
  for (int t = 0; t < trials; ++t) {
    LineSolveInput in = sim.input;
    addCentreNoise(in.views, kNoisePx, rng);
    const ExtrinsicsSolution s = solveLine(in);
    ASSERT_EQ(s.method, "L-bundle");
    for (size_t k = 1; k < n; ++k) {
      const CameraExtrinsics& c = s.cameras[k];
      ASSERT_EQ(c.camera, sim.truth[k].name);
      const auto e = poseError(sim.truth[k].T_base_cam, c.T_base_cam);
      d2[k].push_back(mahalanobis2(e, c.covariance));
      ss_t[k] += e.tail<3>().squaredNorm();
      pred_t[k] += c.covariance.bottomRightCorner<3, 3>().trace();
    }
  }
  for (size_t k = 1; k < n; ++k) {
    const Band band = chiSquareMeanBand(6, trials);
    const double m = meanOf(d2[k]);
    const std::string cam = sim.truth[k].name;
    printBand(what + ", " + cam + " mean d²", m, band, trials);
    std::printf("coverage: %s, %s translation error RMS / predicted 1σ RMS = %.3f\n", what.c_str(),
                cam.c_str(), std::sqrt(ss_t[k] / pred_t[k]));
    EXPECT_TRUE(band.contains(m)) << what << ", " << cam << ": mean Mahalanobis² " << m
                                  << " outside [" << band.lo << ", " << band.hi
                                  << "] of N = " << trials << " χ²(6) draws";
  }
}

TEST(LineCoverage, PaperRigTwoCameras) {
  LineSimConfig cfg;
  cfg.placements = 12;
  cfg.seed = 51;
  expectCovered(noiseless(cfg), 60, 5101, "L, 2 cameras");
}

TEST(LineCoverage, ThreeCamerasInPairsWithTheBase) {
  // cam1-cam2 and cam1-cam3 placements in turn (the daemon's plan for three cameras).
  LineSimConfig cfg;
  cfg.cameras = paperRig(true);
  cfg.target.camera_ranges["cam3"] = {11, 20};
  cfg.placements = 16;
  cfg.seed = 52;
  expectCovered(noiseless(cfg), 40, 5201, "L, 3 cameras");
}

// T_cam2_cam3 against its 1σ from the joint covariance (relativePoseSigma,
// calib/io/result_record.hpp) on the 3-camera rig above. cam2 and cam3 each share placements
// only with the exact base camera, so with exact inputs their cross block is zero and the
// per-camera blocks give the same 1σ (printed); what is held here is method L's path to it.
TEST(LineCoverage, RelativePoseOfTwoNonBaseCamerasFromTheJointCovariance) {
  LineSimConfig cfg;
  cfg.cameras = paperRig(true);
  cfg.target.camera_ranges["cam3"] = {11, 20};
  cfg.placements = 16;
  cfg.seed = 52;
  const LineSimSession sim = noiseless(cfg);
  const Pose truth = sim.truth[1].T_base_cam.inverse() * sim.truth[2].T_base_cam;
  const int trials = 60;
  std::vector<double> d2;
  double ss_t = 0, pred_t = 0;
  std::mt19937_64 rng(5301);
  for (int t = 0; t < trials; ++t) {
    LineSolveInput in = sim.input;
    addCentreNoise(in.views, kNoisePx, rng);
    const LineSolveReport rep = solveLineDetailed(in);
    ResultRecord r;
    r.solution = rep.adjusted;
    r.joint_covariance = rep.joint_covariance;
    const RelativePoseSigma rel = relativePoseSigma(r, sim.truth[1].name, sim.truth[2].name);
    const auto e = poseError(truth, rel.T_a_b);
    d2.push_back(mahalanobis2(e, rel.covariance));
    ss_t += e.tail<3>().squaredNorm();
    pred_t += rel.covariance.bottomRightCorner<3, 3>().trace();
  }
  const Band band = chiSquareMeanBand(6, trials);
  const double m = meanOf(d2);
  printBand("L, 3 cameras in pairs with the base, T_cam2_cam3 mean d²", m, band, trials);
  std::printf("coverage: L T_cam2_cam3 translation error RMS / predicted 1σ RMS = %.3f\n",
              std::sqrt(ss_t / pred_t));
  EXPECT_TRUE(band.contains(m)) << "T_cam2_cam3: mean Mahalanobis² " << m << " outside [" << band.lo
                                << ", " << band.hi << "] of N = " << trials << " χ²(6) draws";
}

}  // namespace
}  // namespace spancal
