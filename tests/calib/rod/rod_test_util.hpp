#pragma once
// Helpers shared by the method-R tests.
#include "calib/core/pose.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/rod/rod_solver.hpp"

namespace spancal {

// Simulated rig with observations (true area centroids + noise unless told otherwise).
inline RodSimulation makeRodCase(int cameras, int placements, uint64_t seed, double noise_px,
                                 CentreModel truth_model = CentreModel::AreaCentroid) {
  RodSimOptions o;
  o.cameras = cameras;
  o.placements = placements;
  o.seed = seed;
  RodSimulation sim = simulateRodRig(o);
  simulateRodObservations(sim.input, sim.truth, truth_model, noise_px, seed * 7919 + 1);
  return sim;
}

// Error of camera k's estimate: rotation (arcsec) and translation (mm) of T_true^-1 T_est.
inline PoseDifference cameraError(const RodSimulation& sim, const ExtrinsicsSolution& s, size_t k) {
  return poseDifference(sim.truth.T_base_cam[k], s.cameras[k].T_base_cam);
}

// Error as the 6-vector (dθ, dt) of the covariance convention: R_est = exp([dθ]x) R_true,
// t_est = t_true + dt (base coordinates).
inline Eigen::Matrix<double, 6, 1> cameraErrorVector(const Pose& truth, const Pose& est) {
  const Eigen::AngleAxisd aa(est.rotation() * truth.rotation().transpose());
  Eigen::Matrix<double, 6, 1> e;
  e << aa.axis() * aa.angle(), est.translation() - truth.translation();
  return e;
}

// The accuracy study's stated tolerances (docs/accuracy.md): fx fy cx cy 0.3 px, k1 0.001,
// p1 p2 0.0002; rod offsets 0.02 mm; plate scale 1e-4. With them the joint adjustment runs its
// weighted passes with refined intrinsics, rod offsets and plate scale.
inline void stateStudyTolerances(RodInput& in) {
  const double s[10] = {0.3, 0.3, 0.3, 0.3, 0, 0.001, 0, 0.0002, 0.0002, 0};
  IntrinsicsCovariance C = IntrinsicsCovariance::Zero();
  for (int i = 0; i < 10; ++i) C(i, i) = s[i] * s[i];
  in.uncertainty.intrinsics.assign(in.cameras.size(), C);
  in.uncertainty.group_offset_sigma_mm.assign(in.rod.group_offsets_mm.size(), 0.02);
  in.uncertainty.group_offset_sigma_mm[0] = 0;
  in.uncertainty.plate_scale_sigma = 1e-4;
}

}  // namespace spancal
