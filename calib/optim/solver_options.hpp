#pragma once
// The Levenberg-Marquardt settings of every adjustment in calib/ (per-view pose, rod poses,
// joint adjustments of methods R and L, intrinsics), in one place as COLMAP's
// BundleAdjustmentOptions: the estimators differ only in the linear solver their structure
// calls for and their iteration budget. Tolerances are tight because the estimates are used
// at the 0.001 px level (docs/accuracy.md); LM stops long before them on converged problems.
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

  ceres::Solver::Options solverOptions() const {
    ceres::Solver::Options o;
    o.linear_solver_type = linear_solver;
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
