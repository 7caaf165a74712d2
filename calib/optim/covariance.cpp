#include "calib/optim/covariance.hpp"

#include <ceres/covariance.h>

#include <cmath>
#include <utility>

#include "calib/core/error.hpp"

namespace spancal {

namespace {
Eigen::Matrix3d hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}
}  // namespace

Eigen::Matrix3d so3LeftJacobian(const Eigen::Vector3d& r) {
  const double th = r.norm();
  const Eigen::Matrix3d K = hat(r);
  if (th < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * K + K * K / 6.0;
  const double th2 = th * th;
  return Eigen::Matrix3d::Identity() + (1 - std::cos(th)) / th2 * K +
         (th - std::sin(th)) / (th2 * th) * K * K;
}

Matrix6d pose6CovarianceToPerturbation(const Pose6& pose, const Matrix6d& cov_pose6) {
  Matrix6d J = Matrix6d::Identity();
  J.topLeftCorner<3, 3>() = so3LeftJacobian(Eigen::Vector3d(pose[0], pose[1], pose[2]));
  return J * cov_pose6 * J.transpose();
}

std::vector<Matrix6d> poseCovariances(ceres::Problem& problem, const std::vector<double*>& blocks,
                                      const std::string& who) {
  ceres::Covariance::Options opt;
  // Dense SVD reports rank deficiency reliably; the problems here are small (6 per camera and
  // per placement). Larger ones use sparse QR.
  opt.algorithm_type = problem.NumParameters() <= 1200 ? ceres::DENSE_SVD : ceres::SPARSE_QR;
  opt.null_space_rank = 0;
  opt.min_reciprocal_condition_number = 1e-14;
  ceres::Covariance cov(opt);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (double* b : blocks) pairs.emplace_back(b, b);
  if (!cov.Compute(pairs, &problem))
    throw SolveError(who +
                     ": the covariance cannot be computed, the data do not determine "
                     "every parameter (rank-deficient Jacobian)");
  std::vector<Matrix6d> out;
  for (double* b : blocks) {
    Eigen::Matrix<double, 6, 6, Eigen::RowMajor> c;
    cov.GetCovarianceBlock(b, b, c.data());
    Pose6 p;
    for (int i = 0; i < 6; ++i) p[static_cast<size_t>(i)] = b[i];
    out.push_back(pose6CovarianceToPerturbation(p, c));
  }
  return out;
}

Eigen::Vector3d sigmaRotationArcsec(const Matrix6d& cov) {
  return cov.diagonal().head<3>().cwiseMax(0).cwiseSqrt() * kRadToArcsec;
}

Eigen::Vector3d sigmaTranslationMm(const Matrix6d& cov) {
  return cov.diagonal().tail<3>().cwiseMax(0).cwiseSqrt();
}

}  // namespace spancal
