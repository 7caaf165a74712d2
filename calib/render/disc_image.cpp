#include "calib/render/disc_image.hpp"

#include <ceres/jet.h>

#include <cmath>
#include <vector>

namespace spancal {

namespace {

// Gauss–Legendre nodes and weights on [0, 1] (Newton on the Legendre recurrence).
void gaussLegendre01(int n, std::vector<double>& x, std::vector<double>& w) {
  x.resize(static_cast<size_t>(n));
  w.resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    double z = std::cos(M_PI * (i + 0.75) / (n + 0.5));
    double dp = 1;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16) break;
    }
    x[static_cast<size_t>(i)] = 0.5 * (1 - z);
    w[static_cast<size_t>(i)] = 1.0 / ((1 - z * z) * dp * dp);  // = (2/((1-z²)p'²)) / 2
  }
}

}  // namespace

DiscImage imageOfDisc(const CameraIntrinsics& cam, const Pose& T, const Disc& disc,
                      int radial_nodes, int angular_nodes) {
  using J2 = ceres::Jet<double, 2>;
  const auto lin_d = cam.linearArray();
  const auto dist_d = cam.dist.asArray();
  J2 lin[5], dist[5];
  for (int i = 0; i < 5; ++i) {
    lin[i] = J2(lin_d[static_cast<size_t>(i)]);
    dist[i] = J2(dist_d[static_cast<size_t>(i)]);
  }
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d t = T.translation();

  DiscImage out;
  out.centre_projection_px = cam.project(T * disc.centre_target);
  out.in_front = true;
  out.inside_image = true;
  const double r = disc.diameter_mm / 2;
  for (int a = 0; a < 360; ++a) {
    const double th = 2 * M_PI * a / 360;
    const Eigen::Vector3d p =
        T * (disc.centre_target + r * Eigen::Vector3d(std::cos(th), std::sin(th), 0));
    if (p.z() <= 0)
      out.in_front = false;
    else if (!cam.inImage(cam.project(p)))
      out.inside_image = false;
  }
  if (!out.in_front) {
    out.inside_image = false;
    return out;
  }

  std::vector<double> gx, gw;
  gaussLegendre01(radial_nodes, gx, gw);
  double A = 0;
  Eigen::Vector2d m1 = Eigen::Vector2d::Zero();
  Eigen::Matrix2d m2 = Eigen::Matrix2d::Zero();
  const Eigen::Vector2d c0 = out.centre_projection_px;  // origin for conditioning
  for (int a = 0; a < angular_nodes; ++a) {
    const double th = 2 * M_PI * (a + 0.5) / angular_nodes;
    const double ca = std::cos(th), sa = std::sin(th);
    for (size_t k = 0; k < gx.size(); ++k) {
      const double rho = r * gx[k];
      const J2 X(disc.centre_target.x() + rho * ca, 0);
      const J2 Y(disc.centre_target.y() + rho * sa, 1);
      J2 pcam[3];
      for (int i = 0; i < 3; ++i) pcam[i] = R(i, 0) * X + R(i, 1) * Y + J2(t(i));
      J2 px[2];
      projectToPixel(lin, dist, pcam, px);
      const double det = std::abs(px[0].v[0] * px[1].v[1] - px[0].v[1] * px[1].v[0]);
      // Polar area element rho d(rho) d(theta); weights: r gw[k] and 2π / angular_nodes.
      const double wgt = det * rho * r * gw[k] * (2 * M_PI / angular_nodes);
      const Eigen::Vector2d q(px[0].a - c0.x(), px[1].a - c0.y());
      A += wgt;
      m1 += wgt * q;
      m2 += wgt * q * q.transpose();
    }
  }
  out.area_px = A;
  const Eigen::Vector2d mean = m1 / A;
  out.centroid_px = c0 + mean;
  out.second_moments_px = m2 / A - mean * mean.transpose();
  return out;
}

}  // namespace spancal
