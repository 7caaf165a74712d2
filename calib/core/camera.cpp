#include "calib/core/camera.hpp"

#include <cmath>
#include <string>

#include "calib/core/error.hpp"

namespace spancal {

Eigen::Matrix3d CameraIntrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, skew, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Eigen::Vector2d CameraIntrinsics::normalisedToPixel(const Eigen::Vector2d& xn) const {
  const auto lin = linearArray();
  const auto d = dist.asArray();
  Eigen::Vector2d px;
  spancal::normalisedToPixel(lin.data(), d.data(), xn.x(), xn.y(), px.data());
  return px;
}

Eigen::Vector2d CameraIntrinsics::project(const Eigen::Vector3d& p_cam) const {
  return normalisedToPixel(Eigen::Vector2d(p_cam.x() / p_cam.z(), p_cam.y() / p_cam.z()));
}

Eigen::Vector2d CameraIntrinsics::pixelToNormalised(const Eigen::Vector2d& px) const {
  // Remove the linear part, then invert the distortion by Gauss-Newton starting from the
  // distorted point (converges in a few steps for |distortion| << 1).
  const double yd = (px.y() - cy) / fy;
  const double xd = (px.x() - cx - skew * yd) / fx;
  const auto d = dist.asArray();
  Eigen::Vector2d x(xd, yd);
  for (int it = 0; it < 50; ++it) {
    double fxd = 0, fyd = 0;
    distortNormalised(d.data(), x.x(), x.y(), &fxd, &fyd);
    const Eigen::Vector2d r(fxd - xd, fyd - yd);
    if (r.squaredNorm() < 1e-30) break;
    // Numeric Jacobian of the distortion: cheap and exact enough for Newton steps.
    constexpr double h = 1e-7;
    double ax = 0, ay = 0, bx = 0, by = 0;
    distortNormalised(d.data(), x.x() + h, x.y(), &ax, &ay);
    distortNormalised(d.data(), x.x(), x.y() + h, &bx, &by);
    Eigen::Matrix2d J;
    J << (ax - fxd) / h, (bx - fxd) / h, (ay - fyd) / h, (by - fyd) / h;
    x -= J.inverse() * r;
  }
  return x;
}

bool CameraIntrinsics::inImage(const Eigen::Vector2d& px, double margin_px) const {
  return px.x() >= -0.5 + margin_px && px.y() >= -0.5 + margin_px &&
         px.x() <= width - 0.5 - margin_px && px.y() <= height - 0.5 - margin_px;
}

void CameraIntrinsics::validate(const std::string& who) const {
  auto bad = [&](const std::string& what) { throw InputError(who + ": " + what); };
  if (!(std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0))
    bad("focal lengths must be positive and finite (fx=" + std::to_string(fx) +
        ", fy=" + std::to_string(fy) + ")");
  if (width <= 0 || height <= 0)
    bad("image size must be positive (" + std::to_string(width) + "x" + std::to_string(height) +
        ")");
  if (!(std::isfinite(cx) && std::isfinite(cy) && cx > -0.5 && cy > -0.5 && cx < width &&
        cy < height))
    bad("principal point (" + std::to_string(cx) + ", " + std::to_string(cy) +
        ") lies outside the image");
  for (double v : dist.asArray())
    if (!std::isfinite(v)) bad("distortion coefficients must be finite");
}

}  // namespace spancal
