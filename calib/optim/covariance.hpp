#pragma once
// Covariance of estimated poses from a solved ceres::Problem, in the convention of
// calib/core/extrinsics.hpp: the estimate is perturbed as R = exp([dθ]×) R̂, t = t̂ + dt, with
// dθ (rad) and dt (mm) in the frame the pose maps INTO (base coordinates for T_base_cam).
//
// Parameter blocks are pose6 = [r (angle-axis), t] of that same pose, so
// R(r + dr) = exp([J_l(r) dr]×) R(r), with J_l the left Jacobian of SO(3): the conversion is
// Σ = diag(J_l, I) Σ_pose6 diag(J_l, I)^T. The result is the inverse Gauss-Newton Hessian
// (J^T J)^-1 of the residuals as they are; callers scale it by σ0² = SSR / dof, or use it at
// the true parameters with residuals divided by the known noise σ for the Cramér-Rao bound.
#include <ceres/problem.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "calib/core/pose.hpp"

namespace spancal {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

// J_l(r) = I + (1 - cos θ)/θ² [r]× + (θ - sin θ)/θ³ [r]×², θ = |r|.
Eigen::Matrix3d so3LeftJacobian(const Eigen::Vector3d& r);

// Covariance of a pose6 block -> covariance of (dθ, dt) as above.
Matrix6d pose6CovarianceToPerturbation(const Pose6& pose, const Matrix6d& cov_pose6);

// (J^T J)^-1 blocks of the given pose6 parameter blocks, converted as above (unscaled).
// Throws SolveError naming `who` if the problem does not determine them (rank deficient).
std::vector<Matrix6d> poseCovariances(ceres::Problem& problem, const std::vector<double*>& blocks,
                                      const std::string& who);

// 1σ of the rotation (arcsec, about the axes of the frame) and translation (mm).
Eigen::Vector3d sigmaRotationArcsec(const Matrix6d& cov);
Eigen::Vector3d sigmaTranslationMm(const Matrix6d& cov);

}  // namespace spancal
