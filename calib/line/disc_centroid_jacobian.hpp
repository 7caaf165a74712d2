#pragma once
// The disc's area centroid (calib/geometry/disc_projection.hpp, discImageCentroid) with its
// Jacobian in closed form: method L's measurement model at a fraction of the cost of Ceres'
// Jets through the rim samples (issue 23).
//
// Why: discImageCentroid evaluated on Jets carries every partial (12 for a camera's chain, 23
// with the intrinsics as blocks) through every operation of every rim sample, the intrinsics
// included even when they are constants: ~40x the point model's cost per residual, and 40x
// method L's solve. Here the rim is differentiated once, in doubles, with respect to the nine
// numbers it depends on — the disc centre Pc and the rim's two half-axes A = r R e1, B = r R e2
// in the camera frame (a rim point is P(θ) = Pc + cos θ A + sin θ B) — plus the intrinsics;
// the pose chain (a few dozen operations per residual) keeps Ceres' Jets, and the two are
// joined by the chain rule (DiscCentroidFast below).
//
// Same quadrature as discImageCentroid (trapezoid rule on Green's theorem, K rim angles, the
// moments relative to the projected centre), rearranged: the pixel map is affine, so the
// moments are sums over the distorted normalised rim and the focal lengths, skew and principal
// point enter in closed form (cx, cy cancel from the moments):
//   S_A = Σ Δx ẏ − Δy ẋ,  S_xx = Σ Δx² ẏ,  S_xy = Σ Δx Δy ẏ,  S_yy = Σ Δy² ẏ,  S_yyx = Σ Δy² ẋ,
//   (Δx, Δy) = distorted rim point − distorted centre, (ẋ, ẏ) its θ-derivative;
//   u = u0 + (fx² S_xx + 2 fx s S_xy + s² S_yy) / (fx S_A),  v = v0 − fy (fx S_yyx + s S_yy) / (fx
//   S_A),
// which equals discImageCentroid's px sums term by term (to rounding). Its gradient is taken in
// reverse: the weights ∂(u,v)/∂S first, then one pass over the samples through distortion
// (its first and second derivatives, camera.hpp's OpenCV model), perspective division and the
// rim's linear dependence on (Pc, A, B). tests/calib/line/test_disc_centroid_jacobian.cpp
// checks value and Jacobian against discImageCentroid on Jets.
#include <ceres/jet.h>

#include <array>
#include <cmath>
#include <type_traits>
#include <vector>

#include "calib/geometry/disc_projection.hpp"
#include "calib/optim/reprojection_costs.hpp"

namespace spancal {

// Rim samples of method L's fast model. The bar's discs are small against their distance
// (Ø6-9 mm at ~1 m: r/Z ≈ 0.004), and the trapezoid rule's error falls geometrically with K:
// on the bar's sessions (hand-placed, displays turned up to 40°) K = 8 differs from K = 16 by
// ≤ 2e-11 px (test_disc_centroid_jacobian), 4e-9 of the detector's 0.005 px noise.
constexpr int kLineRimSamples = 8;
constexpr int kMaxRimSamples = 64;

struct DiscCentroidDerivatives {
  double px[2] = {0, 0};     // the centroid, px
  double d_core[2][9] = {};  // ∂px / ∂(Pc, A, B)
  double d_lin[2][5] = {};   // ∂px / ∂(fx fy cx cy skew)
  double d_dist[2][5] = {};  // ∂px / ∂(k1 k2 p1 p2 k3), when asked for
};

namespace disc_detail {

// OpenCV distortion at (x, y): value, Jacobian J (symmetric: J12 = J21) and, for the tangent,
// the derivatives of J's entries.
struct Distorted {
  double xd, yd, j11, j12, j22;
  double j11x, j11y, j12y, j22y;  // ∂J11/∂x, ∂J11/∂y (= ∂J12/∂x), ∂J12/∂y (= ∂J22/∂x), ∂J22/∂y
};

inline Distorted distort(const double* d, double x, double y, bool second) {
  const double k1 = d[0], k2 = d[1], p1 = d[2], p2 = d[3], k3 = d[4];
  const double r2 = x * x + y * y;
  const double rad = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double rad1 = k1 + r2 * (2 * k2 + 3 * k3 * r2);  // d rad / d r2
  Distorted o{};
  o.xd = x * rad + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  o.yd = y * rad + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  o.j11 = rad + 2 * x * x * rad1 + 2 * p1 * y + 6 * p2 * x;
  o.j12 = 2 * x * y * rad1 + 2 * p1 * x + 2 * p2 * y;
  o.j22 = rad + 2 * y * y * rad1 + 6 * p1 * y + 2 * p2 * x;
  if (second) {
    const double rad2 = 2 * k2 + 6 * k3 * r2;  // d² rad / d r2²
    o.j11x = 6 * x * rad1 + 4 * x * x * x * rad2 + 6 * p2;
    o.j11y = 2 * y * rad1 + 4 * x * x * y * rad2 + 2 * p1;
    o.j12y = 2 * x * rad1 + 4 * x * y * y * rad2 + 2 * p2;
    o.j22y = 6 * y * rad1 + 4 * y * y * y * rad2 + 6 * p1;
  }
  return o;
}

// ∂(xd, yd) and ∂J / ∂(k1 k2 p1 p2 k3) at (x, y).
struct DistortionPartials {
  double xd[5], yd[5], j11[5], j12[5], j22[5];
};

inline DistortionPartials distortionPartials(double x, double y) {
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double xx = x * x, yy = y * y, xy = x * y;
  return {{x * r2, x * r4, 2 * xy, r2 + 2 * xx, x * r6},
          {y * r2, y * r4, r2 + 2 * yy, 2 * xy, y * r6},
          {r2 + 2 * xx, r4 + 4 * xx * r2, 2 * y, 6 * x, r6 + 6 * xx * r4},
          {2 * xy, 4 * xy * r2, 2 * x, 2 * y, 6 * xy * r4},
          {r2 + 2 * yy, r4 + 4 * yy * r2, 6 * y, 2 * x, r6 + 6 * yy * r4}};
}

}  // namespace disc_detail

namespace disc_detail {

// cos, sin of the K rim angles 2πk/K, K = 1..kMaxRimSamples: computed once (the Jet path
// spent 12 % of method L's solve in sincos of the same angles).
inline const std::vector<std::array<double, 2>>& rimAngles(int K) {
  static const auto tables = [] {
    std::array<std::vector<std::array<double, 2>>, kMaxRimSamples + 1> t;
    for (int n = 1; n <= kMaxRimSamples; ++n)
      for (int k = 0; k < n; ++k) {
        const double th = 2.0 * M_PI * k / n;
        t[static_cast<size_t>(n)].push_back({std::cos(th), std::sin(th)});
      }
    return t;
  }();
  return tables.at(static_cast<size_t>(K));
}

struct RimSample {
  double cs, sn, P2, D2, x, y, dx, dy;  // angle; depths; undistorted rim point and tangent
  Distorted d;
  double dxd, dyd;  // distorted tangent
};

// The centre's distortion and the five moment sums; `store` (K entries, or null) keeps the
// samples for the gradient pass.
struct RimSums {
  double x0, y0;
  Distorted c;
  double sA = 0, sXX = 0, sXY = 0, sYY = 0, sYYx = 0;
};

inline RimSums rimSums(const double* dist, const double* Pc, const double* A, const double* B,
                       int K, RimSample* store) {
  RimSums m;
  m.x0 = Pc[0] / Pc[2], m.y0 = Pc[1] / Pc[2];
  m.c = distort(dist, m.x0, m.y0, false);
  const std::vector<std::array<double, 2>>& angles = rimAngles(K);
  for (int k = 0; k < K; ++k) {
    RimSample s;
    s.cs = angles[static_cast<size_t>(k)][0], s.sn = angles[static_cast<size_t>(k)][1];
    double P[3], D[3];
    for (int i = 0; i < 3; ++i) {
      P[i] = Pc[i] + s.cs * A[i] + s.sn * B[i];
      D[i] = s.cs * B[i] - s.sn * A[i];
    }
    s.P2 = P[2], s.D2 = D[2];
    s.x = P[0] / P[2], s.y = P[1] / P[2];
    s.dx = (D[0] - s.x * D[2]) / P[2], s.dy = (D[1] - s.y * D[2]) / P[2];
    s.d = distort(dist, s.x, s.y, store != nullptr);
    s.dxd = s.d.j11 * s.dx + s.d.j12 * s.dy;
    s.dyd = s.d.j12 * s.dx + s.d.j22 * s.dy;
    const double ex = s.d.xd - m.c.xd, ey = s.d.yd - m.c.yd;
    m.sA += ex * s.dyd - ey * s.dxd;
    m.sXX += ex * ex * s.dyd;
    m.sXY += ex * ey * s.dyd;
    m.sYY += ey * ey * s.dyd;
    m.sYYx += ey * ey * s.dxd;
    if (store) store[k] = s;
  }
  return m;
}

}  // namespace disc_detail

// Value only: the centroid (px) of the disc with centre Pc and rim half-axes A, B.
inline void discCentroidValue(const double* lin, const double* dist, const double* Pc,
                              const double* A, const double* B, int K, double* px) {
  const disc_detail::RimSums m = disc_detail::rimSums(dist, Pc, A, B, K, nullptr);
  const double fx = lin[0], fy = lin[1], sk = lin[4];
  const double Dn = fx * m.sA;
  px[0] = fx * m.c.xd + sk * m.c.yd + lin[2] +
          (fx * fx * m.sXX + 2 * fx * sk * m.sXY + sk * sk * m.sYY) / Dn;
  px[1] = fy * m.c.yd + lin[3] - fy * (fx * m.sYYx + sk * m.sYY) / Dn;
}

// The area centroid of the disc with centre Pc and rim half-axes A, B (camera frame, mm) and
// its derivatives; `with_dist`: also ∂/∂distortion. lin = fx fy cx cy skew, dist = k1 k2 p1
// p2 k3 (camera.hpp). K ≤ kMaxRimSamples.
inline void discCentroidWithJacobian(const double* lin, const double* dist, const double* Pc,
                                     const double* A, const double* B, int K, bool with_dist,
                                     DiscCentroidDerivatives& out) {
  using disc_detail::Distorted;
  disc_detail::RimSample smp[kMaxRimSamples];
  const disc_detail::RimSums m = disc_detail::rimSums(dist, Pc, A, B, K, smp);
  const Distorted& c = m.c;
  const double x0 = m.x0, y0 = m.y0;
  const double sA = m.sA, sXX = m.sXX, sXY = m.sXY, sYY = m.sYY, sYYx = m.sYYx;
  const double fx = lin[0], fy = lin[1], sk = lin[4];
  const double Dn = fx * sA;
  const double Mx = fx * fx * sXX + 2 * fx * sk * sXY + sk * sk * sYY;
  const double My = fx * sYYx + sk * sYY;
  out.px[0] = fx * c.xd + sk * c.yd + lin[2] + Mx / Dn;
  out.px[1] = fy * c.yd + lin[3] - fy * My / Dn;

  // Intrinsics' linear part, in closed form.
  double(&dl)[2][5] = out.d_lin;
  dl[0][0] = c.xd + (2 * fx * sXX + 2 * sk * sXY) / Dn - Mx * sA / (Dn * Dn);
  dl[0][1] = 0;
  dl[0][2] = 1;
  dl[0][3] = 0;
  dl[0][4] = c.yd + (2 * fx * sXY + 2 * sk * sYY) / Dn;
  dl[1][0] = -fy * sYYx / Dn + fy * My * sA / (Dn * Dn);
  dl[1][1] = c.yd - My / Dn;
  dl[1][2] = 0;
  dl[1][3] = 1;
  dl[1][4] = -fy * sYY / Dn;

  // Weights ∂px_o / ∂S_j, j = A, xx, xy, yy, yyx.
  const double w[2][5] = {{-Mx * fx / (Dn * Dn), fx * fx / Dn, 2 * fx * sk / Dn, sk * sk / Dn, 0},
                          {fy * My * fx / (Dn * Dn), 0, 0, -fy * sk / Dn, -fy * fx / Dn}};
  for (int o = 0; o < 2; ++o) {
    double* gz = out.d_core[o];
    for (int i = 0; i < 9; ++i) gz[i] = 0;
    double* gd = out.d_dist[o];
    for (int i = 0; i < 5; ++i) gd[i] = 0;
    const double wA = w[o][0], wXX = w[o][1], wXY = w[o][2], wYY = w[o][3], wYYx = w[o][4];
    // ∂px_o / ∂(distorted centre): direct, and through every Δ (accumulated below).
    double g_xc = o == 0 ? fx : 0, g_yc = o == 0 ? sk : fy;
    for (int k = 0; k < K; ++k) {
      const disc_detail::RimSample& s = smp[k];
      const double ex = s.d.xd - c.xd, ey = s.d.yd - c.yd;
      // ∂ / ∂(xd, yd, ẋd, ẏd) of the sample's terms.
      const double gxd = wA * s.dyd + 2 * wXX * ex * s.dyd + wXY * ey * s.dyd;
      const double gyd =
          -wA * s.dxd + wXY * ex * s.dyd + 2 * wYY * ey * s.dyd + 2 * wYYx * ey * s.dxd;
      const double gdxd = -wA * ey + wYYx * ey * ey;
      const double gdyd = wA * ex + wXX * ex * ex + wXY * ex * ey + wYY * ey * ey;
      g_xc -= gxd;
      g_yc -= gyd;
      // Through distortion to (x, y, ẋ, ẏ) of the undistorted normalised rim.
      const Distorted& d = s.d;
      double gx = gxd * d.j11 + gyd * d.j12 + gdxd * (d.j11x * s.dx + d.j11y * s.dy) +
                  gdyd * (d.j11y * s.dx + d.j12y * s.dy);
      double gy = gxd * d.j12 + gyd * d.j22 + gdxd * (d.j11y * s.dx + d.j12y * s.dy) +
                  gdyd * (d.j12y * s.dx + d.j22y * s.dy);
      const double gdx = gdxd * d.j11 + gdyd * d.j12;
      const double gdy = gdxd * d.j12 + gdyd * d.j22;
      if (with_dist) {
        const disc_detail::DistortionPartials q = disc_detail::distortionPartials(s.x, s.y);
        for (int i = 0; i < 5; ++i)
          gd[i] += gxd * q.xd[i] + gyd * q.yd[i] + gdxd * (q.j11[i] * s.dx + q.j12[i] * s.dy) +
                   gdyd * (q.j12[i] * s.dx + q.j22[i] * s.dy);
      }
      // Perspective division: x = P0/P2, ẋ = (D0 − x D2)/P2 (and y).
      gx -= gdx * s.D2 / s.P2;
      gy -= gdy * s.D2 / s.P2;
      const double iP = 1 / s.P2;
      const double gP[3] = {gx * iP, gy * iP,
                            -(gx * s.x + gy * s.y + gdx * s.dx + gdy * s.dy) * iP};
      const double gD[3] = {gdx * iP, gdy * iP, -(gdx * s.x + gdy * s.y) * iP};
      // P = Pc + cos θ A + sin θ B, D = cos θ B − sin θ A.
      for (int i = 0; i < 3; ++i) {
        gz[i] += gP[i];
        gz[3 + i] += s.cs * gP[i] - s.sn * gD[i];
        gz[6 + i] += s.sn * gP[i] + s.cs * gD[i];
      }
    }
    // The distorted centre to Pc.
    const double gx0 = g_xc * c.j11 + g_yc * c.j12, gy0 = g_xc * c.j12 + g_yc * c.j22;
    gz[0] += gx0 / Pc[2];
    gz[1] += gy0 / Pc[2];
    gz[2] -= (gx0 * x0 + gy0 * y0) / Pc[2];
    if (with_dist) {
      const disc_detail::DistortionPartials q = disc_detail::distortionPartials(x0, y0);
      for (int i = 0; i < 5; ++i) gd[i] += g_xc * q.xd[i] + g_yc * q.yd[i];
    }
  }
}

// Measurement model (reprojection_costs.hpp's interface): the disc's area centroid, as
// DiscCentroidReprojection, with the rim's derivatives in closed form. On doubles: the value;
// on Jets: value and partials from discCentroidWithJacobian, chained to the Jets' partials of
// (Pc, A, B), lin and dist (the pose chain stays automatic).
struct DiscCentroidFast {
  CirclePoint c;
  int rim_samples = kLineRimSamples;

  template <typename T>
  bool operator()(const T* lin, const T* dist, const T* R, const T* t, const T& scale,
                  T* residual) const {
    const T X = scale * c.X, Y = scale * c.Y, r = scale * (0.5 * c.diameter);
    T core[9];
    for (int i = 0; i < 3; ++i) {
      core[i] = R[3 * i] * X + R[3 * i + 1] * Y + t[i];
      core[3 + i] = r * R[3 * i];
      core[6 + i] = r * R[3 * i + 1];
    }
    if constexpr (std::is_same_v<T, double>) {
      discCentroidValue(lin, dist, core, core + 3, core + 6, rim_samples, residual);
      residual[0] -= c.u;
      residual[1] -= c.v;
    } else {
      double z[9], l[5], d[5];
      for (int i = 0; i < 9; ++i) z[i] = core[i].a;
      bool dist_varies = false;
      for (int i = 0; i < 5; ++i) {
        l[i] = lin[i].a, d[i] = dist[i].a;
        dist_varies = dist_varies || !dist[i].v.isZero();
      }
      DiscCentroidDerivatives g;
      discCentroidWithJacobian(l, d, z, z + 3, z + 6, rim_samples, dist_varies, g);
      for (int o = 0; o < 2; ++o) {
        T& e = residual[o];
        e.a = g.px[o] - (o == 0 ? c.u : c.v);
        e.v.setZero();
        for (int i = 0; i < 9; ++i) e.v += g.d_core[o][i] * core[i].v;
        for (int i = 0; i < 5; ++i) {
          e.v += g.d_lin[o][i] * lin[i].v;
          if (dist_varies) e.v += g.d_dist[o][i] * dist[i].v;
        }
      }
    }
    return true;
  }
};

}  // namespace spancal
