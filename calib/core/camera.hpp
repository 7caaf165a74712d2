#pragma once
// Pinhole camera with OpenCV's distortion model (k1 k2 p1 p2 k3) plus a skew term.
// Conventions (docs/conventions.md): pixel (0,0) is the centre of the top-left pixel,
// u to the right, v down; camera frame x right, y down, z forward (optical axis).
#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <string>

namespace spancal {

struct Distortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  std::array<double, 5> asArray() const { return {k1, k2, p1, p2, k3}; }
  static Distortion fromArray(const double* d) { return {d[0], d[1], d[2], d[3], d[4]}; }
};

// Covariance of the intrinsics in the order fx fy cx cy skew k1 k2 p1 p2 k3 (px², unitless²);
// a zero row/column is a value held exactly (skew, k3 when not estimated).
using IntrinsicsCovariance = Eigen::Matrix<double, 10, 10>;

struct CameraIntrinsics {
  double fx = 0, fy = 0;  // focal lengths, px
  double cx = 0, cy = 0;  // principal point, px
  double skew = 0;        // K(0,1), px
  Distortion dist;
  int width = 0, height = 0;  // image size, px

  // Layout used by the cost functors: fx fy cx cy skew.
  std::array<double, 5> linearArray() const { return {fx, fy, cx, cy, skew}; }
  Eigen::Matrix3d K() const;

  // Camera-frame point -> pixel. Points behind the camera are projected anyway (callers
  // check z > 0 where it matters).
  Eigen::Vector2d project(const Eigen::Vector3d& p_cam) const;
  // Normalised (undistorted) image coordinates -> pixel.
  Eigen::Vector2d normalisedToPixel(const Eigen::Vector2d& xn) const;
  // Pixel -> undistorted normalised coordinates (iterative inversion of the distortion;
  // accurate to 1e-12 inside the image for any lens this appliance meets).
  Eigen::Vector2d pixelToNormalised(const Eigen::Vector2d& px) const;
  bool inImage(const Eigen::Vector2d& px, double margin_px = 0) const;

  // Throws InputError naming `who` when the values cannot describe a camera.
  void validate(const std::string& who) const;
};

// A camera as both methods' solvers know it: its name (as the session and the config spell
// it) and its intrinsics.
struct NamedCamera {
  std::string name;
  CameraIntrinsics intrinsics;
};

// Templated forms for Ceres autodiff. lin = fx fy cx cy skew, dist = k1 k2 p1 p2 k3.
template <typename T>
void distortNormalised(const T* dist, const T& x, const T& y, T* xd, T* yd) {
  const T r2 = x * x + y * y;
  const T radial = T(1) + r2 * (dist[0] + r2 * (dist[1] + r2 * dist[4]));
  *xd = x * radial + T(2) * dist[2] * x * y + dist[3] * (r2 + T(2) * x * x);
  *yd = y * radial + dist[2] * (r2 + T(2) * y * y) + T(2) * dist[3] * x * y;
}

template <typename T>
void normalisedToPixel(const T* lin, const T* dist, const T& x, const T& y, T* px) {
  T xd, yd;
  distortNormalised(dist, x, y, &xd, &yd);
  px[0] = lin[0] * xd + lin[4] * yd + lin[2];
  px[1] = lin[1] * yd + lin[3];
}

template <typename T>
void projectToPixel(const T* lin, const T* dist, const T* p_cam, T* px) {
  normalisedToPixel(lin, dist, p_cam[0] / p_cam[2], p_cam[1] / p_cam[2], px);
}

}  // namespace spancal
