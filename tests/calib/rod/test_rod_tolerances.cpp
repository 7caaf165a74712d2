// Method R with inputs that carry a stated 1σ (issue 12; calib/rod/rod_solver.hpp): the
// refined fit's residual scale, and its covariance against drawn inputs (synthetic centres).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>

#include "tests/calib/rod/rod_test_util.hpp"

namespace spancal {
namespace {

// Stated tolerances of the study (docs/accuracy.md): fx fy cx cy 0.3 px, k1 0.001, p1 p2
// 0.0002; rod offset 0.02 mm; plate scale 1e-4.
IntrinsicsCovariance statedCovariance() {
  // camera.hpp order: fx fy cx cy skew k1 k2 p1 p2 k3.
  const double s[10] = {0.3, 0.3, 0.3, 0.3, 0, 0.001, 0, 0.0002, 0.0002, 0};
  IntrinsicsCovariance C = IntrinsicsCovariance::Zero();
  for (int i = 0; i < 10; ++i) C(i, i) = s[i] * s[i];
  return C;
}

void stateTolerances(RodInput& in) {
  in.uncertainty.intrinsics.assign(in.cameras.size(), statedCovariance());
  in.uncertainty.group_offset_sigma_mm.assign(in.rod.group_offsets_mm.size(), 0.02);
  in.uncertainty.group_offset_sigma_mm[0] = 0;
  in.uncertainty.plate_scale_sigma = 1e-4;
}

RodSimulation tiltedCase(int placements, uint64_t seed, double noise_px) {
  RodSimOptions o;
  o.placements = placements;
  o.seed = seed;
  o.tilt_max_deg = 3;
  RodSimulation sim = simulateRodRig(o);
  simulateRodObservations(sim.input, sim.truth, CentreModel::AreaCentroid, noise_px, seed * 7 + 3);
  return sim;
}

TEST(RodTolerances, RefinedResidualScaleIsTheNoiseAtTheRefinedPlateScale) {
  // The plate given 5σ too large: the refinement moves its scale, and the residual scale the
  // fit reports (and weights the images with) must be that of the refined plate. It was
  // computed with the given plate, 3-5× the noise on rendered sessions: the predicted 1σ was
  // twice the bound (docs/accuracy.md).
  RodSimulation sim = tiltedCase(5, 11, 0.005);
  stateTolerances(sim.input);
  for (double* v : {&sim.input.target.pitch_x_mm, &sim.input.target.pitch_y_mm,
                    &sim.input.target.large_diameter_mm, &sim.input.target.normal_diameter_mm,
                    &sim.input.target.small_diameter_mm})
    *v *= 1 + 5e-4;
  const RodSolution s = solveRodJoint(sim.input);
  std::printf("refined plate scale %.6f (%.1fσ), σ0 %.5f px, weighted with %.5f px, %d passes\n",
              s.refined.plate_scale, s.refined.plate_scale_shift_sigma, s.extrinsics.sigma0_px,
              s.refined.residual_sigma_px, s.refined.passes);
  EXPECT_GT(std::abs(s.refined.plate_scale - 1), 1e-5);  // it did move
  EXPECT_NEAR(s.extrinsics.sigma0_px, 0.005, 0.0005);
  EXPECT_NEAR(s.refined.residual_sigma_px / s.extrinsics.sigma0_px, 1.0, 0.03);
}

TEST(RodTolerances, CovarianceWithPriorsAgreesWithMonteCarlo) {
  // 16 draws of the inputs from their stated covariance (and of the noise): the mean of
  // e^T Σ^-1 e of camera 2 is 6 when the refined covariance is right.
  const int trials = 16;
  double m2 = 0;
  for (int k = 0; k < trials; ++k) {
    RodSimulation sim = tiltedCase(5, 21, 0.005);
    simulateRodObservations(sim.input, sim.truth, CentreModel::AreaCentroid, 0.005, 500 + k);
    RodInput in = sim.input;
    stateTolerances(in);
    std::mt19937_64 rng(900 + k);
    std::normal_distribution<double> N;
    const IntrinsicsCovariance C = statedCovariance();
    for (auto& c : in.cameras) {
      auto l = c.intrinsics.linearArray();
      auto d = c.intrinsics.dist.asArray();
      for (size_t i = 0; i < 5; ++i) {
        l[i] += std::sqrt(C(static_cast<int>(i), static_cast<int>(i))) * N(rng);
        d[i] += std::sqrt(C(static_cast<int>(i) + 5, static_cast<int>(i) + 5)) * N(rng);
      }
      c.intrinsics.fx = l[0], c.intrinsics.fy = l[1], c.intrinsics.cx = l[2],
      c.intrinsics.cy = l[3];
      c.intrinsics.dist = Distortion::fromArray(d.data());
    }
    in.rod.group_offsets_mm[1] += 0.02 * N(rng);
    const double s = 1 + 1e-4 * N(rng);
    for (double* v : {&in.target.pitch_x_mm, &in.target.pitch_y_mm, &in.target.large_diameter_mm,
                      &in.target.normal_diameter_mm, &in.target.small_diameter_mm})
      *v *= s;
    const RodSolution r = solveRodJoint(in);
    const auto e = cameraErrorVector(sim.truth.T_base_cam[1], r.parameters.T_base_cam[1]);
    m2 += e.dot(r.extrinsics.cameras[1].covariance.ldlt().solve(e)) / trials;
  }
  std::printf("refined inputs, %d draws: mean Mahalanobis² %.2f (expect 6)\n", trials, m2);
  EXPECT_GT(m2, 6 * 0.55);
  EXPECT_LT(m2, 6 * 1.6);
}

}  // namespace
}  // namespace spancal
