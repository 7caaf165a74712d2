// Frozen copy of calib/detect/ellipse_fit.cpp at commit 64ced65 (before issue 23), moved to
// namespace spancal::baseline: the A/B reference that bench_detect and bench_detect_accuracy time
// and score against the product detector in the same run. Not product code; do not edit.
#include "bench/detect/baseline/baseline.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <cmath>

namespace spancal::baseline {

std::optional<EllipseFit> fitEllipse(const std::vector<Eigen::Vector2d>& points) {
  const size_t n = points.size();
  if (n < 6) return std::nullopt;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(n);
  double spread = 0;
  for (const auto& p : points) spread += (p - mean).squaredNorm();
  const double s = std::sqrt(spread / static_cast<double>(n));
  if (!(s > 0)) return std::nullopt;

  // Scatter blocks of the split design matrix D1 = [x² xy y²], D2 = [x y 1].
  Eigen::Matrix3d S1 = Eigen::Matrix3d::Zero(), S2 = Eigen::Matrix3d::Zero(),
                  S3 = Eigen::Matrix3d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector2d q = (p - mean) / s;
    const Eigen::Vector3d d1(q.x() * q.x(), q.x() * q.y(), q.y() * q.y());
    const Eigen::Vector3d d2(q.x(), q.y(), 1);
    S1 += d1 * d1.transpose();
    S2 += d1 * d2.transpose();
    S3 += d2 * d2.transpose();
  }
  const Eigen::FullPivLU<Eigen::Matrix3d> lu3(S3);
  if (!lu3.isInvertible()) return std::nullopt;
  const Eigen::Matrix3d T = -lu3.solve(S2.transpose());
  const Eigen::Matrix3d M0 = S1 + S2 * T;
  Eigen::Matrix3d M;  // C1⁻¹ M0 with C1 the 4AC − B² constraint block
  M.row(0) = M0.row(2) / 2;
  M.row(1) = -M0.row(1);
  M.row(2) = M0.row(0) / 2;
  const Eigen::EigenSolver<Eigen::Matrix3d> es(M);
  int best = -1;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d v = es.eigenvectors().col(k).real();
    if (4 * v(0) * v(2) - v(1) * v(1) > 0) best = k;
  }
  if (best < 0) return std::nullopt;
  const Eigen::Vector3d a1 = es.eigenvectors().col(best).real();
  const Eigen::Vector3d a2 = T * a1;

  // Back to input coordinates: q = (p − m)/s.
  const double A = a1(0) / (s * s), B = a1(1) / (s * s), C = a1(2) / (s * s);
  const double D0 = a2(0) / s, E0 = a2(1) / s, F0 = a2(2);
  const double mx = mean.x(), my = mean.y();
  EllipseFit fit;
  fit.conic << A, B, C, D0 - 2 * A * mx - B * my, E0 - 2 * C * my - B * mx,
      A * mx * mx + B * mx * my + C * my * my - D0 * mx - E0 * my + F0;
  const auto& c = fit.conic;
  Eigen::Matrix2d Q;
  Q << 2 * c(0), c(1), c(1), 2 * c(2);
  fit.centre = Q.inverse() * Eigen::Vector2d(-c(3), -c(4));
  double sum2 = 0;
  for (const auto& p : points) {
    const double x = p.x(), y = p.y();
    const double f = c(0) * x * x + c(1) * x * y + c(2) * y * y + c(3) * x + c(4) * y + c(5);
    const double gx = 2 * c(0) * x + c(1) * y + c(3), gy = c(1) * x + 2 * c(2) * y + c(4);
    sum2 += f * f / (gx * gx + gy * gy);
  }
  fit.rms_residual = std::sqrt(sum2 / static_cast<double>(n));
  return fit;
}

}  // namespace spancal::baseline
