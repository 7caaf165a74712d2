#pragma once
// Covariance of the estimates of a solved ceres::Problem: the one implementation every
// estimator in calib/ uses (per-view pose, joint adjustments of methods R and L, intrinsics).
//
// Gauss-Newton: C = H^-1, H = sum_k w_k J_k^T J_k over sources k of residual blocks (by default
// one source, every residual block, w = 1: C = (J^T J)^-1 of the residuals as they are; callers
// scale by sigma0^2 = SSR / dof, or use it at the true parameters with residuals divided by the
// noise sigma for the Cramer-Rao bound). Every non-constant parameter block is estimated, so a
// requested block's covariance is marginal over all the others (placements, intrinsics, ...).
//
// Conditioning: parameters of a 35 m camera chain range from 1e-4 rad to 1e4 mm, so H spans
// ~30 orders of magnitude while its information is well determined. H is scaled to unit
// diagonal (Jacobi / column scaling of J, D = sqrt(diag H)), factored by a pivoted dense LDLT
// and the rank is judged on the scaled pivots; C = D^-1 (D^-1 H D^-1)^-1 D^-1. (ceres::Covariance
// on the unscaled Jacobian called 16 cameras rank-deficient at rcond 2.9e-15.)
//
// Pose blocks are pose6 = [r (angle-axis), t]; the convention of calib/core/extrinsics.hpp
// perturbs R = exp([dθ]×) R̂, t = t̂ + dt in the frame the pose maps INTO, and
// R(r + dr) = exp([J_l(r) dr]×) R(r), so Σ = diag(J_l, I) Σ_pose6 diag(J_l, I)^T.
#include <ceres/problem.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "calib/core/pose.hpp"

namespace spancal {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct CovarianceRequest {
  // Blocks whose joint covariance is wanted, in this order (ambient coordinates; a constant
  // block, or the fixed part of a SubsetManifold block, has zero covariance).
  std::vector<const double*> blocks;
  // Optional split of the residual blocks into sources with weights (e.g. image residuals with
  // 1/sigma0^2 and whitened priors with 1); empty: one source, every residual block, weight 1.
  struct Source {
    std::vector<ceres::ResidualBlockId> residual_blocks;
    double weight = 1;
  };
  std::vector<Source> sources;
  // Constant blocks whose values are uncertain (inputs held fixed, e.g. intrinsics not
  // refined): their covariance (ambient, no manifold) propagates into the estimates,
  // C += S Σ_c S^T with S = H_ee^-1 H_ec (the "consider" covariance). Each is one more entry
  // of by_source, after the sources.
  struct Considered {
    double* block = nullptr;
    Eigen::MatrixXd covariance;
  };
  std::vector<Considered> considered;
};

struct CovarianceResult {
  Eigen::MatrixXd covariance;  // over the requested blocks, stacked
  std::vector<int> offset;     // row of each requested block in `covariance`
  std::vector<int> size;
  // Per source k: C (w_k H_k) C over the requested blocks; they sum to `covariance`, so this
  // is the share of each source (error budget), then one entry per considered block. Empty
  // unless sources or considered blocks were given.
  std::vector<Eigen::MatrixXd> by_source;

  Eigen::MatrixXd block(size_t i, size_t j) const {
    return covariance.block(offset[i], offset[j], size[i], size[j]);
  }
};

// Throws SolveError naming `who` when the data do not determine every estimated parameter
// (a scaled pivot below 1e-12 of the largest, or a parameter no residual depends on).
CovarianceResult normalEquationCovariance(ceres::Problem& problem, const CovarianceRequest& request,
                                          const std::string& who);

// Covariance of a given b held at its value, from the joint covariance [C_aa C_ab; C_ba C_bb]:
// the Schur complement C_aa − C_ab C_bb⁺ C_ba. Components of b with zero variance (held exactly)
// drop out; C_bb⁺ is taken on unit-diagonal scaling, its eigenvalues below 1e-12 of the largest
// dropped (fx in px², k1 unitless).
Eigen::MatrixXd conditionalCovariance(const Eigen::MatrixXd& C_aa, const Eigen::MatrixXd& C_ab,
                                      const Eigen::MatrixXd& C_bb);

// J_l(r) = I + (1 - cos θ)/θ² [r]× + (θ - sin θ)/θ³ [r]×², θ = |r|.
Eigen::Matrix3d so3LeftJacobian(const Eigen::Vector3d& r);

// Covariance of a pose6 block -> covariance of (dθ, dt) as above.
Matrix6d pose6CovarianceToPerturbation(const Pose6& pose, const Matrix6d& cov_pose6);

// (J^T J)^-1 blocks of the given pose6 parameter blocks (normalEquationCovariance), converted
// to the perturbation convention (unscaled).
std::vector<Matrix6d> poseCovariances(ceres::Problem& problem, const std::vector<double*>& blocks,
                                      const std::string& who);

// 1σ of the rotation (arcsec, about the axes of the frame) and translation (mm).
Eigen::Vector3d sigmaRotationArcsec(const Matrix6d& cov);
Eigen::Vector3d sigmaTranslationMm(const Matrix6d& cov);

}  // namespace spancal
