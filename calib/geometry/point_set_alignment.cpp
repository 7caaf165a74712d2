#include "calib/geometry/point_set_alignment.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <string>

#include "calib/core/error.hpp"

namespace spancal {

PointSetAlignment alignPointSets(const std::vector<Eigen::Vector3d>& a,
                                 const std::vector<Eigen::Vector3d>& b) {
  if (a.size() != b.size())
    throw SolveError("point-set alignment: " + std::to_string(a.size()) + " and " +
                     std::to_string(b.size()) + " points do not correspond");
  const size_t n = a.size();
  if (n < 3)
    throw SolveError("point-set alignment: needs at least 3 points, got " + std::to_string(n));
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    ca += a[i];
    cb += b[i];
  }
  ca /= static_cast<double>(n);
  cb /= static_cast<double>(n);
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();  // cross-covariance Σ (a - ca)(b - cb)^T
  double spread = 0;
  for (size_t i = 0; i < n; ++i) {
    S += (a[i] - ca) * (b[i] - cb).transpose();
    spread += (b[i] - cb).squaredNorm();
  }
  if (!std::isfinite(S.sum())) throw SolveError("point-set alignment: the points are not finite");
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d sv = svd.singularValues();
  // Collinear points leave a free rotation about their line: two zero singular values.
  if (!(sv(1) > 1e-10 * std::max(spread, 1e-300)))
    throw SolveError("point-set alignment: the points are (nearly) collinear");
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
  PointSetAlignment out;
  out.T_a_b.linear() = svd.matrixU() * D * svd.matrixV().transpose();
  out.T_a_b.translation() = ca - out.T_a_b.linear() * cb;
  double ss = 0;
  for (size_t i = 0; i < n; ++i) ss += (a[i] - out.T_a_b * b[i]).squaredNorm();
  out.rms_mm = std::sqrt(ss / static_cast<double>(n));
  return out;
}

}  // namespace spancal
