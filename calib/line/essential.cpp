#include "calib/line/essential.hpp"

#include <Eigen/Dense>
#include <string>

#include "calib/core/error.hpp"

namespace spancal {

namespace {

// Hartley's conditioning: centroid to the origin, mean distance sqrt(2).
Eigen::Matrix3d conditioning(const std::vector<Eigen::Vector2d>& x) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : x) c += p;
  c /= static_cast<double>(x.size());
  double d = 0;
  for (const auto& p : x) d += (p - c).norm();
  d /= static_cast<double>(x.size());
  const double s = d > 0 ? std::sqrt(2.0) / d : 1.0;
  Eigen::Matrix3d T;
  T << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
  return T;
}

}  // namespace

EightPointResult essentialEightPoint(const std::vector<Eigen::Vector2d>& xa,
                                     const std::vector<Eigen::Vector2d>& xb) {
  if (xa.size() != xb.size())
    throw InputError("eight-point: " + std::to_string(xa.size()) + " points in view a but " +
                     std::to_string(xb.size()) + " in view b");
  if (xa.size() < 8)
    throw SolveError("eight-point: needs at least 8 correspondences, got " +
                     std::to_string(xa.size()));
  const Eigen::Matrix3d Ta = conditioning(xa), Tb = conditioning(xb);
  Eigen::MatrixXd M(static_cast<Eigen::Index>(xa.size()), 9);
  for (size_t i = 0; i < xa.size(); ++i) {
    const Eigen::Vector3d a = Ta * xa[i].homogeneous(), b = Tb * xb[i].homogeneous();
    // b^T F a = sum_rc b_r F_rc a_c, F row-major in the 9 unknowns.
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) M(static_cast<Eigen::Index>(i), 3 * r + c) = b(r) * a(c);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeFullV);
  EightPointResult out;
  for (int k = 0; k < 9; ++k)
    out.design_singular_values[static_cast<size_t>(k)] =
        k < svd.singularValues().size() ? svd.singularValues()(k) : 0.0;
  const Eigen::Matrix<double, 9, 1> f = svd.matrixV().col(8);
  Eigen::Matrix3d F;
  F << f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7), f(8);
  Eigen::Matrix3d E = Tb.transpose() * F * Ta;
  // Project onto the essential manifold: equal non-zero singular values.
  const Eigen::JacobiSVD<Eigen::Matrix3d> se(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  out.E = se.matrixU() * Eigen::Vector3d(1, 1, 0).asDiagonal() * se.matrixV().transpose();
  return out;
}

Eigen::Vector3d triangulate(const std::vector<Pose>& T_cam_base,
                            const std::vector<Eigen::Vector2d>& xn) {
  Eigen::MatrixXd M(2 * static_cast<Eigen::Index>(xn.size()), 4);
  for (size_t i = 0; i < xn.size(); ++i) {
    const Eigen::Matrix<double, 3, 4> P = T_cam_base[i].matrix().topRows<3>();
    const auto r = static_cast<Eigen::Index>(2 * i);
    M.row(r) = xn[i].x() * P.row(2) - P.row(0);
    M.row(r + 1) = xn[i].y() * P.row(2) - P.row(1);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  return X.head<3>() / X(3);
}

RelativePose decomposeEssential(const Eigen::Matrix3d& E, const std::vector<Eigen::Vector2d>& xa,
                                const std::vector<Eigen::Vector2d>& xb) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  if (U.determinant() < 0) U = -U;
  if (V.determinant() < 0) V = -V;
  Eigen::Matrix3d W;
  W << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  const Eigen::Matrix3d Rs[2] = {U * W * V.transpose(), U * W.transpose() * V.transpose()};
  const Eigen::Vector3d u3 = U.col(2);
  RelativePose best;
  best.in_front = -1;
  for (const auto& R : Rs)
    for (double sign : {1.0, -1.0}) {
      Pose T_b_a = Pose::Identity();
      T_b_a.linear() = R;
      T_b_a.translation() = sign * u3;
      const std::vector<Pose> views{Pose::Identity(), T_b_a};
      int front = 0;
      for (size_t i = 0; i < xa.size(); ++i) {
        const Eigen::Vector3d X = triangulate(views, {xa[i], xb[i]});
        if (X.z() > 0 && (T_b_a * X).z() > 0) ++front;
      }
      if (front > best.in_front) best = {R, sign * u3, front};
    }
  if (2 * best.in_front <= static_cast<int>(xa.size()))
    throw SolveError(
        "essential matrix: no decomposition puts most points in front of both "
        "cameras (" +
        std::to_string(best.in_front) + " of " + std::to_string(xa.size()) +
        "); the correspondences are inconsistent");
  return best;
}

}  // namespace spancal
