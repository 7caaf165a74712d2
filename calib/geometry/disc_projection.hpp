#pragma once
// Image area centroid of a disc on the target plane: the perspective-bias model.
//
// A detector of solid circles measures the area (grey-level) centroid of each blob. Under
// perspective and lens distortion that centroid is NOT the image of the circle's centre: for
// method R's rig (f = 1601 px, 740-850 mm, Ø30/Ø60 circles, tilts of 10-40°) the two differ by
// ~0.2 px RMS and up to ~1 px for the Ø60 circles, far above the detector noise. Predicting
// the centroid instead of the projected centre removes that bias from every fit.
//
// Method: the image of the disc rim, c(θ) = π(R (C + r (cos θ, sin θ, 0)) + t), with π the full
// camera model (pinhole + OpenCV distortion), is a smooth closed curve. Green's theorem turns
// the area and first moments of the region it bounds into contour integrals,
//   A = ½∮(a b' − b a') dθ,  ∬a = ½∮ a² b' dθ,  ∬b = −½∮ b² a' dθ,
// (a, b) = c(θ) − c_0 relative to the projected centre c_0 (for conditioning), with the exact
// tangent c'(θ) from the chain rule below. The integrands are smooth and 2π-periodic, so the
// trapezoid rule on K equally spaced angles converges geometrically (not as 1/K² like the
// shoelace polygon of K rim points).
//
// Accuracy, measured (tests/calib/geometry/test_disc_projection.cpp) against a shoelace
// polygon of 200 000 rim points, over Ø15-Ø60 discs on method R's rig at tilts up to 50°,
// anywhere in the 1282×1026 image, the paper's Table 1 camera 1 (f = 1601.6 px, k1 = -0.0706,
// p1 = 0.0081):
//   K = 8: 8e-7 px max;  K = 16, 24, 32: < 3e-10 px (the reference's own error floor).
//   (A 48-point shoelace polygon of rim points, for comparison: 4e-3 px max.)
// kDefaultRimSamples = 16 is therefore exact for every purpose here (detector noise
// 0.005-0.1 px). The modelled bias itself on those cases: 0.5 px RMS, 1.5 px max (Ø60).
//
// Templated on the scalar so Ceres' Jets flow through (pose or intrinsics derivatives).
#include <cmath>

#include "calib/core/camera.hpp"

namespace spancal {

constexpr int kDefaultRimSamples = 16;

// p_out = R p + t, R row-major 3×3.
template <typename T>
void rigidTransform(const T* R, const T* t, const T* p, T* p_out) {
  p_out[0] = R[0] * p[0] + R[1] * p[1] + R[2] * p[2] + t[0];
  p_out[1] = R[3] * p[0] + R[4] * p[1] + R[5] * p[2] + t[1];
  p_out[2] = R[6] * p[0] + R[7] * p[1] + R[8] * p[2] + t[2];
}

// Pixel of the target-plane point (X, Y, 0) seen through T_cam_target = (R, t).
// lin = fx fy cx cy skew, dist = k1 k2 p1 p2 k3 (camera.hpp).
template <typename T>
void projectTargetPoint(const T* lin, const T* dist, const T* R, const T* t, const T& X, const T& Y,
                        T* px) {
  const T p[3] = {X, Y, T(0)};
  T pc[3];
  rigidTransform(R, t, p, pc);
  projectToPixel(lin, dist, pc, px);
}

// Pixel position and its derivative along the rim of a disc, at rim angle θ given by
// (cos θ, sin θ). Chain rule through rigid transform, perspective division, distortion, K.
template <typename T>
void projectRimPoint(const T* lin, const T* dist, const T* R, const T* t, const T& cx_t,
                     const T& cy_t, const T& radius, double c, double s, T* px, T* dpx) {
  const T p[3] = {cx_t + radius * c, cy_t + radius * s, T(0)};
  T P[3];
  rigidTransform(R, t, p, P);
  // dP/dθ = R * radius * (-sin θ, cos θ, 0)
  const T dP0 = radius * (R[1] * c - R[0] * s);
  const T dP1 = radius * (R[4] * c - R[3] * s);
  const T dP2 = radius * (R[7] * c - R[6] * s);
  const T x = P[0] / P[2], y = P[1] / P[2];
  const T dx = (dP0 - x * dP2) / P[2], dy = (dP1 - y * dP2) / P[2];

  const T& k1 = dist[0];
  const T& k2 = dist[1];
  const T& p1 = dist[2];
  const T& p2 = dist[3];
  const T& k3 = dist[4];
  const T r2 = x * x + y * y;
  const T dr2 = T(2) * (x * dx + y * dy);
  const T radial = T(1) + r2 * (k1 + r2 * (k2 + r2 * k3));
  const T dradial = (k1 + r2 * (T(2) * k2 + T(3) * k3 * r2)) * dr2;
  const T xy = x * y, dxy = dx * y + x * dy;
  const T xd = x * radial + T(2) * p1 * xy + p2 * (r2 + T(2) * x * x);
  const T yd = y * radial + p1 * (r2 + T(2) * y * y) + T(2) * p2 * xy;
  const T dxd = dx * radial + x * dradial + T(2) * p1 * dxy + p2 * (dr2 + T(4) * x * dx);
  const T dyd = dy * radial + y * dradial + p1 * (dr2 + T(4) * y * dy) + T(2) * p2 * dxy;

  px[0] = lin[0] * xd + lin[4] * yd + lin[2];
  px[1] = lin[1] * yd + lin[3];
  dpx[0] = lin[0] * dxd + lin[4] * dyd;
  dpx[1] = lin[1] * dyd;
}

// Area centroid (px) of the image of the disc of centre (cx_t, cy_t) on the target plane Z = 0
// and diameter `diameter`, seen through T_cam_target = (R row-major, t), with K rim samples.
// The whole disc must lie in front of the camera (it always does for a visible target).
template <typename T>
void discImageCentroid(const T* lin, const T* dist, const T* R, const T* t, const T& cx_t,
                       const T& cy_t, const T& diameter, T* centroid_px,
                       int K = kDefaultRimSamples) {
  T c0[2];
  projectTargetPoint(lin, dist, R, t, cx_t, cy_t, c0);
  const T radius = diameter * T(0.5);
  T area(0), mx(0), my(0);
  for (int k = 0; k < K; ++k) {
    const double th = 2.0 * M_PI * k / K;
    T px[2], d[2];
    projectRimPoint(lin, dist, R, t, cx_t, cy_t, radius, std::cos(th), std::sin(th), px, d);
    const T a = px[0] - c0[0], b = px[1] - c0[1];
    area += a * d[1] - b * d[0];
    mx += a * a * d[1];
    my -= b * b * d[0];
  }
  // The ½ and the 2π/K weights cancel between moments and area.
  centroid_px[0] = c0[0] + mx / area;
  centroid_px[1] = c0[1] + my / area;
}

// Area (px²) of the image of the same disc (Green's theorem on the projected rim, K samples):
// what a blob detector's area measures, for checking the imaged sizes against the stated
// target (the model-fit gates of calib/rod and calib/line).
inline double discImageArea(const double* lin, const double* dist, const double* R, const double* t,
                            double cx_t, double cy_t, double diameter, int K = 32) {
  double c0[2];
  projectTargetPoint(lin, dist, R, t, cx_t, cy_t, c0);
  double area = 0;
  for (int k = 0; k < K; ++k) {
    const double th = 2.0 * M_PI * k / K;
    double px[2], d[2];
    projectRimPoint(lin, dist, R, t, cx_t, cy_t, 0.5 * diameter, std::cos(th), std::sin(th), px, d);
    area += (px[0] - c0[0]) * d[1] - (px[1] - c0[1]) * d[0];
  }
  return area * M_PI / K;
}

}  // namespace spancal
