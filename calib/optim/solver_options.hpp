#pragma once
// The trust-region settings of every adjustment in calib/ (per-view pose, rod poses, joint
// adjustments of methods R and L, intrinsics), in one place as COLMAP's
// BundleAdjustmentOptions: the estimators differ only in the linear solver their structure
// calls for, their iteration budget and, for method L, the trust-region strategy. Tolerances
// are tight because the estimates are used at the 0.001 px level (docs/accuracy.md); the
// solver stops long before them on converged problems.
#include <ceres/solver.h>

namespace spancal {

struct AdjustmentOptions {
  // DENSE_QR for one block (a view's pose), DENSE_SCHUR for cameras x placements, where the
  // placement (rod, bar) blocks are eliminated first.
  ceres::LinearSolverType linear_solver = ceres::DENSE_SCHUR;
  int max_iterations = 200;
  double function_tolerance = 1e-13;
  double parameter_tolerance = 1e-13;
  double gradient_tolerance = 1e-16;
  int num_threads = 1;  // the daemon runs one solve per session; detection owns the cores
  // Levenberg-Marquardt damps every step by μ·diag(JᵀJ); along a direction whose curvature is
  // far below its columns' diagonal (method L's intrinsics against the bar's range, held only
  // by their priors; the display rolls) the damped step is a small fraction of the Gauss-Newton
  // one and LM crawls to its iteration cap short of the minimum. Dogleg takes the Gauss-Newton
  // step whenever it lies in the trust region.
  ceres::TrustRegionStrategyType trust_region = ceres::LEVENBERG_MARQUARDT;

  ceres::Solver::Options solverOptions() const {
    ceres::Solver::Options o;
    o.linear_solver_type = linear_solver;
    o.trust_region_strategy_type = trust_region;
    o.max_num_iterations = max_iterations;
    o.function_tolerance = function_tolerance;
    o.parameter_tolerance = parameter_tolerance;
    o.gradient_tolerance = gradient_tolerance;
    o.num_threads = num_threads;
    o.logging_type = ceres::SILENT;
    return o;
  }
};

// A single small block (one view's pose): QR on the 2n x 6 Jacobian.
inline AdjustmentOptions singleBlockAdjustment(int max_iterations = 100) {
  AdjustmentOptions o;
  o.linear_solver = ceres::DENSE_QR;
  o.max_iterations = max_iterations;
  return o;
}

// Cameras and placements (methods R, L, intrinsics): Schur complement on the placements.
inline AdjustmentOptions jointAdjustment(int max_iterations = 200) {
  AdjustmentOptions o;
  o.max_iterations = max_iterations;
  return o;
}

}  // namespace spancal
