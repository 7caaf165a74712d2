// Method R's 1σ held to account (issue 21): Monte Carlo over the detection noise of rigs whose
// cameras are linked only through shared placements, as an operator calibrates a row of cameras
// with one two-group rod moved along it. The mean over N trials of each camera's
// eᵀ Σ⁻¹ e (e its error against the truth, Σ the solution's own covariance) must lie in the
// 99.9 % interval of the mean of N χ²(6) draws: an inflated 1σ fails as surely as a small one.
// Synthetic centres (true area centroids plus Gaussian noise), no rendering.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "calib/io/result_record.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/rod/rod_solver.hpp"
#include "support/coverage.hpp"

namespace spancal {
namespace {

using namespace spancal::testing;

// A detector on real images (docs/accuracy.md, "Synthetic observations").
constexpr double kNoisePx = 0.05;

// `cameras` in a row, placements in turn in front of each neighbouring pair (k, k+1), the
// rod's first group seen by camera k and its second by k+1: camera k+2 shares no placement with
// camera k and is reached through k+1 (the closed form's breadth-first tree is the chain).
// The rig is simulateRodRig's (camera k at k·W along one long rod); the rod of pair k is that
// rod's stretch from k·W, so every view is one the simulation checked for visibility.
// Observations are the noiseless area centroids.
RodSimulation chainRig(int cameras, int per_pair, uint64_t seed) {
  RodSimOptions o;
  o.cameras = cameras;
  o.placements = (cameras - 1) * per_pair;
  o.seed = seed;
  RodSimulation sim = simulateRodRig(o);
  RodInput& in = sim.input;
  const auto pairOf = [&](int placement) { return placement % (cameras - 1); };
  std::vector<TargetView> views;
  for (const auto& v : in.views) {
    const int k = in.rod.camera_group.at(v.camera), pair = pairOf(v.placement);
    if (k != pair && k != pair + 1) continue;
    TargetView w = v;
    w.group = k - pair;
    views.push_back(w);
  }
  for (auto& [p, T] : sim.truth.T_base_rod)
    T = T * Pose(Eigen::Translation3d(pairOf(p) * o.spacing_mm * in.rod.direction_target));
  in.views = views;
  in.rod.group_offsets_mm = {0, o.spacing_mm};
  in.rod.camera_group.clear();
  simulateRodObservations(in, sim.truth, CentreModel::AreaCentroid, 0, 0);
  return sim;
}

// Per non-base camera: the mean Mahalanobis² of N noise draws, and the RMS of the translation
// error against the RMS predicted 1σ (for the record).
struct Coverage {
  std::vector<std::vector<double>> d2;  // [camera][trial]
  std::vector<double> ss_t, pred_t;     // Σ|dt|², Σ trace Σ_t per camera
};

Coverage runTrials(const RodSimulation& sim, int trials, uint64_t seed) {
  const size_t n = sim.input.cameras.size();
  Coverage c;
  c.d2.resize(n);
  c.ss_t.assign(n, 0);
  c.pred_t.assign(n, 0);
  std::mt19937_64 rng(seed);
  for (int t = 0; t < trials; ++t) {
    RodInput in = sim.input;
    addCentreNoise(in.views, kNoisePx, rng);
    const ExtrinsicsSolution s = solveRodJoint(in).extrinsics;
    for (size_t k = 1; k < n; ++k) {
      const auto e = poseError(sim.truth.T_base_cam[k], s.cameras[k].T_base_cam);
      c.d2[k].push_back(mahalanobis2(e, s.cameras[k].covariance));
      c.ss_t[k] += e.tail<3>().squaredNorm();
      c.pred_t[k] += s.cameras[k].covariance.bottomRightCorner<3, 3>().trace();
    }
  }
  return c;
}

void expectCovered(const Coverage& c, const std::string& what) {
  for (size_t k = 1; k < c.d2.size(); ++k) {
    const int n = static_cast<int>(c.d2[k].size());
    const Band band = chiSquareMeanBand(6, n);
    const double m = meanOf(c.d2[k]);
    printBand(what + ", cam" + std::to_string(k + 1) + " mean d²", m, band, n);
    std::printf("coverage: %s, cam%zu translation error RMS / predicted 1σ RMS = %.3f\n",
                what.c_str(), k + 1, std::sqrt(c.ss_t[k] / c.pred_t[k]));
    EXPECT_TRUE(band.contains(m)) << what << ", cam" << k + 1 << ": mean Mahalanobis² " << m
                                  << " outside [" << band.lo << ", " << band.hi << "] of N = " << n
                                  << " χ²(6) draws";
  }
}

TEST(RodCoverage, ThreeCamerasInAChain) {
  const RodSimulation sim = chainRig(3, 3, 41);
  // cam3 never shares a placement with the base camera.
  for (const auto& v : sim.input.views) {
    if (v.camera != "cam3") continue;
    for (const auto& w : sim.input.views)
      EXPECT_FALSE(w.placement == v.placement && w.camera == "cam1") << v.placement;
  }
  expectCovered(runTrials(sim, 60, 4101), "R, 3 cameras in a chain");
}

// The transform between the two non-base cameras of the chain, T_cam2_cam3, against its 1σ
// from the joint covariance (relativePoseSigma, calib/io/result_record.hpp): the quantity a
// measurement system using cam2 and cam3 together needs. Both are placed through the same
// placements (cam3 only through cam2), so their errors are strongly correlated and the
// per-camera blocks alone (cross block zero) overstate it; that figure is printed, not asserted.
TEST(RodCoverage, RelativePoseOfTwoNonBaseCamerasFromTheJointCovariance) {
  const RodSimulation sim = chainRig(3, 3, 41);
  const Pose truth = sim.truth.T_base_cam[1].inverse() * sim.truth.T_base_cam[2];
  std::vector<double> d2, d2_blocks;
  double ss_t = 0, pred_t = 0, pred_t_blocks = 0;
  std::mt19937_64 rng(4301);
  const int trials = 60;
  for (int t = 0; t < trials; ++t) {
    RodInput in = sim.input;
    addCentreNoise(in.views, kNoisePx, rng);
    const RodSolution s = solveRodJoint(in);
    ResultRecord r;
    r.solution = s.extrinsics;
    r.joint_covariance = s.joint_covariance;
    const RelativePoseSigma rel = relativePoseSigma(r, "cam2", "cam3");
    const auto e = poseError(truth, rel.T_a_b);
    d2.push_back(mahalanobis2(e, rel.covariance));
    const CameraExtrinsics &c2 = s.extrinsics.cameras[1], &c3 = s.extrinsics.cameras[2];
    const Eigen::Matrix<double, 6, 6> blocks =
        relativePoseCovariance(c2.T_base_cam, c3.T_base_cam, c2.covariance,
                               Eigen::Matrix<double, 6, 6>::Zero(), c3.covariance);
    d2_blocks.push_back(mahalanobis2(e, blocks));
    ss_t += e.tail<3>().squaredNorm();
    pred_t += rel.covariance.bottomRightCorner<3, 3>().trace();
    pred_t_blocks += blocks.bottomRightCorner<3, 3>().trace();
  }
  const Band band = chiSquareMeanBand(6, trials);
  const double m = meanOf(d2);
  printBand("R, 3 cameras in a chain, T_cam2_cam3 mean d² (joint covariance)", m, band, trials);
  printBand("R, 3 cameras in a chain, T_cam2_cam3 mean d² (per-camera blocks only)",
            meanOf(d2_blocks), band, trials);
  std::printf(
      "coverage: T_cam2_cam3 translation error RMS %.4f mm, predicted 1σ RMS %.4f mm (joint), "
      "%.4f mm (per-camera blocks only)\n",
      std::sqrt(ss_t / trials), std::sqrt(pred_t / trials), std::sqrt(pred_t_blocks / trials));
  EXPECT_TRUE(band.contains(m)) << "T_cam2_cam3: mean Mahalanobis² " << m << " outside [" << band.lo
                                << ", " << band.hi << "] of N = " << trials << " χ²(6) draws";
}

TEST(RodCoverage, FourCamerasInAChain) {
  const RodSimulation sim = chainRig(4, 3, 42);
  expectCovered(runTrials(sim, 40, 4201), "R, 4 cameras in a chain");
}

}  // namespace
}  // namespace spancal
