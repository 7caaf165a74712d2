#include "calib/geometry/homography.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <string>

#include "calib/core/error.hpp"

namespace spancal {
namespace {

// Similarity moving the centroid to 0 and the mean distance to sqrt(2) (Hartley).
Eigen::Matrix3d normaliser(const std::vector<Eigen::Vector2d>& pts, const char* which) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : pts) c += p;
  c /= static_cast<double>(pts.size());
  double d = 0;
  for (const auto& p : pts) d += (p - c).norm();
  d /= static_cast<double>(pts.size());
  if (!(d > 0) || !std::isfinite(d))
    throw SolveError(std::string("homography: the ") + which +
                     " points coincide or are not finite");
  const double s = std::sqrt(2.0) / d;
  Eigen::Matrix3d N;
  N << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
  return N;
}

}  // namespace

Eigen::Matrix3d homographyDlt(const std::vector<Eigen::Vector2d>& plane,
                              const std::vector<Eigen::Vector2d>& image) {
  if (plane.size() != image.size())
    throw SolveError("homography: " + std::to_string(plane.size()) + " plane points but " +
                     std::to_string(image.size()) + " image points");
  const int n = static_cast<int>(plane.size());
  if (n < 4)
    throw SolveError("homography: needs at least 4 correspondences, got " + std::to_string(n));
  const Eigen::Matrix3d Np = normaliser(plane, "plane");
  const Eigen::Matrix3d Ni = normaliser(image, "image");
  Eigen::MatrixXd A(2 * n, 9);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d X = Np * plane[static_cast<size_t>(k)].homogeneous();
    const Eigen::Vector3d x = Ni * image[static_cast<size_t>(k)].homogeneous();
    A.row(2 * k) << 0, 0, 0, -x.z() * X.transpose(), x.y() * X.transpose();
    A.row(2 * k + 1) << x.z() * X.transpose(), 0, 0, 0, -x.x() * X.transpose();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd s = svd.singularValues();
  // A plane-to-image map in general position leaves a 1-D null space; collinear points leave
  // at least two (nearly) zero singular values.
  if (!(s(7) > 1e-8 * s(0)))
    throw SolveError("homography: the points are (nearly) collinear; singular values " +
                     std::to_string(s(7)) + " / " + std::to_string(s(0)));
  const Eigen::VectorXd h = svd.matrixV().col(8);
  Eigen::Matrix3d Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  Eigen::Matrix3d H = Ni.inverse() * Hn * Np;
  H /= H.norm();
  if (H(2, 2) < 0) H = -H;
  return H;
}

}  // namespace spancal
