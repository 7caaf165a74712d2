#include "calib/detect/band_classify.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace spancal::detail {

namespace {

// Integer sums of one row's pixels in column indices and grey levels (exact), moved to
// coordinates about the window centre xc when added to RowSums.
struct IntSums {
  int64_t n = 0, x = 0, xx = 0, i = 0, xi = 0, ii = 0;
  void addTo(RowSums& out, double xc) const {
    const auto dn = static_cast<double>(n), dsx = static_cast<double>(x);
    const auto dsi = static_cast<double>(i);
    out.n += dn;
    out.x += dsx - dn * xc;
    out.xx += static_cast<double>(xx) - 2 * xc * dsx + dn * xc * xc;
    out.i += dsi;
    out.xi += static_cast<double>(xi) - xc * dsi;
    out.ii += static_cast<double>(ii);
  }
};

// Sums of columns [xa, xb) (all of them when Masked is false, else those no other component
// covers, marking them core in kv). Integer sums: the compiler vectorises integer reductions;
// Acc = int32_t is enough for 8-bit images in windows narrower than 1800 px.
template <bool Masked, typename T, typename Acc>
void runSums(int xa, int xb, const T* iv, const uint8_t* tv, uint8_t* kv, IntSums& out) {
  Acc n = 0, sx = 0, sxx = 0, si = 0, sxi = 0, sii = 0;
  for (int x = xa; x < xb; ++x) {
    Acc mine = 1;
    if constexpr (Masked) {
      mine = tv[x] == 0;
      kv[x] = static_cast<uint8_t>(mine);
    }
    const Acc v = static_cast<Acc>(iv[x]) * mine;
    n += mine;
    sx += mine * x;
    sxx += mine * x * x;
    si += v;
    sxi += v * x;
    sii += v * v;
  }
  out.n += n;
  out.x += sx;
  out.xx += sxx;
  out.i += si;
  out.xi += sxi;
  out.ii += sii;
}

// (x − xc, py, I) of columns [xa, xb) to the lists at p.
template <typename T>
void storeRun(int xa, int xb, double xc, float py, const T* iv, float* px, float* py_out,
              float* pi) {
  const auto x0 = static_cast<float>(xa - xc);
  for (int k = 0; k < xb - xa; ++k) {
    px[k] = x0 + static_cast<float>(k);  // half-integers: exact
    py_out[k] = py;
    pi[k] = static_cast<float>(iv[xa + k]);
  }
}

struct RowGeometry {
  float q00, q01, q11, b2, r2;  // rim ellipse matrix, squared band and band + ring widths
  float cx, dy;                 // rim centre column, row offset from the rim centre
};

// Class of columns [xa, xb) of one row from the Sampson distance to the rim ellipse, in single
// precision and without branches, so that the compiler vectorises it (4 pixels an instruction
// on SSE2).
void classRun(int xa, int xb, const RowGeometry& geo, const uint8_t* tv, uint8_t* kv) {
  const RowGeometry g = geo;  // locals: the uint8 stores below cannot alias them
  const float q01dy = g.q01 * g.dy, q11dy = g.q11 * g.dy;
  for (int x = xa; x < xb; ++x) {
    const float dx = static_cast<float>(x) - g.cx;
    const float gx = g.q00 * dx + q01dy, gy = g.q01 * dx + q11dy;  // ∇f / 2
    const float f = dx * gx + g.dy * gy - 1.0f;
    const float f2 = f * f, g2 = 4.0f * (gx * gx + gy * gy);
    // 2 band, else 1 inside, else 3 ring, else 0, and 0 under another component: in bit
    // operations (a chain of conditionals does not vectorise).
    const int in_band = f2 <= g.b2 * g2, inside = f < 0, in_ring = f2 <= g.r2 * g2;
    const int not_band = in_band ^ 1, mine = tv[x] == 0;
    const int ring_bit = not_band & (inside ^ 1) & in_ring;
    kv[x] = static_cast<uint8_t>(
        ((in_band << 1) | (not_band & inside) | (ring_bit << 1) | ring_bit) & -mine);
  }
}

}  // namespace

template <typename T>
void classifyBand(const cv::Mat& I, const cv::Mat& other, const RimEllipse& rim, int band, int ring,
                  cv::Mat& cls, MeasureScratch& sc, PlaneFit& core, PlaneFit& ring_fit) {
  const bool narrow_sums = sizeof(T) == 1 && I.cols < 1800;
  const double xc = I.cols / 2.0, yc = I.rows / 2.0;  // local origin (conditioning)
  // Room for every pixel of the window in the band and ring lists: stores without checks.
  for (auto* v : {&sc.band_x, &sc.band_y, &sc.band_i, &sc.ring_x, &sc.ring_y, &sc.ring_i})
    if (v->size() < I.total()) v->resize(I.total());
  float *bx = sc.band_x.data(), *by = sc.band_y.data(), *bi = sc.band_i.data();
  float *rx = sc.ring_x.data(), *ry = sc.ring_y.data(), *ri = sc.ring_i.data();
  size_t nb = 0, nr = 0;
  const double q00 = rim.Q(0, 0), q01 = rim.Q(0, 1), q11 = rim.Q(1, 1);
  const double b2 = double(band) * band, r2 = double(band + ring) * (band + ring);
  // Rows are classified per pixel only where the class is in doubt. With u = Q^½ d and λmax
  // the larger eigenvalue of Q, |∇f| = 2|Q d| ≤ 2√λmax |u|, so the Sampson distance is at least
  // (|u|² − 1) / (2√λmax |u|) outside and (1 − |u|²) / (2√λmax |u|) inside: pixels with
  // |u| beyond ρ_out are certainly ignored (0), pixels with |u| within ρ_in certainly core (1),
  // unless another component covers them. One pixel of margin absorbs rounding.
  const double tr = q00 + q11, dq = std::sqrt((q00 - q11) * (q00 - q11) + 4 * q01 * q01);
  const bool bounded = (tr - dq) / 2 > 0;
  const double sl = std::sqrt(std::max(0.0, (tr + dq) / 2));
  const double ko = (band + ring) * sl, ki = band * sl;
  const double rho_out = (ko + std::sqrt(ko * ko + 1)) * (1 + 1e-6);
  const double rho_in = (std::sqrt(ki * ki + 1) - ki) * (1 - 1e-6);
  // Pixel columns where d^T Q d < ρ² on the row at dy (x0 > x1 when none).
  auto span = [&](double dy, double rho, bool inwards, int& x0, int& x1) {
    const double disc = (q01 * dy) * (q01 * dy) - q00 * (q11 * dy * dy - rho * rho);
    if (!(disc > 0)) {
      x0 = 0;
      x1 = -1;
      return;
    }
    const double sq = std::sqrt(disc), off = xc + rim.c.x();
    const double a = (-q01 * dy - sq) / q00 + off, b = (-q01 * dy + sq) / q00 + off;
    x0 = inwards ? static_cast<int>(std::ceil(a)) + 1 : static_cast<int>(std::floor(a)) - 1;
    x1 = inwards ? static_cast<int>(std::floor(b)) - 1 : static_cast<int>(std::ceil(b)) + 1;
  };
  RowGeometry g{static_cast<float>(q00),
                static_cast<float>(q01),
                static_cast<float>(q11),
                static_cast<float>(b2),
                static_cast<float>(r2),
                static_cast<float>(xc + rim.c.x()),
                0.0f};
  for (int y = 0; y < I.rows; ++y) {
    const T* iv = I.ptr<T>(y);
    const uint8_t* tv = other.ptr<uint8_t>(y);
    uint8_t* kv = cls.ptr<uint8_t>(y);
    const double dy = y - yc - rim.c.y();
    const float py = static_cast<float>(y - yc);
    g.dy = static_cast<float>(dy);
    IntSums cs, rs;  // core and ring pixels of this row
    // Per-pixel classes, then each run of one class to its sums and lists.
    auto sums = [&](int xa, int xb, IntSums& out) {
      if (narrow_sums)
        runSums<false, T, int32_t>(xa, xb, iv, tv, kv, out);
      else
        runSums<false, T, int64_t>(xa, xb, iv, tv, kv, out);
    };
    auto classify = [&](int xa, int xb) {
      classRun(xa, xb, g, tv, kv);
      for (int x = xa; x < xb;) {
        const uint8_t c = kv[x];
        int e = x + 1;
        while (e < xb && kv[e] == c) ++e;
        if (c == 1) {
          sums(x, e, cs);
        } else if (c == 2) {
          storeRun(x, e, xc, py, iv, bx + nb, by + nb, bi + nb);
          nb += static_cast<size_t>(e - x);
        } else if (c == 3) {
          sums(x, e, rs);
          storeRun(x, e, xc, py, iv, rx + nr, ry + nr, ri + nr);
          nr += static_cast<size_t>(e - x);
        }
        x = e;
      }
    };
    int xo0 = 0, xo1 = I.cols - 1, xi0 = 0, xi1 = -1;
    if (bounded) {
      span(dy, rho_out, false, xo0, xo1);
      span(dy, rho_in, true, xi0, xi1);
      xo0 = std::max(xo0, 0);
      xo1 = std::min(xo1, I.cols - 1);
      xi0 = std::max(xi0, xo0);
      xi1 = std::min(xi1, xo1);
    }
    if (xo0 > xo1) {
      std::fill(kv, kv + I.cols, uint8_t{0});
    } else {
      std::fill(kv, kv + xo0, uint8_t{0});
      std::fill(kv + xo1 + 1, kv + I.cols, uint8_t{0});
      if (xi0 > xi1) {
        classify(xo0, xo1 + 1);
      } else {
        classify(xo0, xi0);
        if (narrow_sums)
          runSums<true, T, int32_t>(xi0, xi1 + 1, iv, tv, kv, cs);
        else
          runSums<true, T, int64_t>(xi0, xi1 + 1, iv, tv, kv, cs);
        classify(xi1 + 1, xo1 + 1);
      }
    }
    RowSums c_row, r_row;
    cs.addTo(c_row, xc);
    rs.addTo(r_row, xc);
    core.addRow(c_row, y - yc);
    ring_fit.addRow(r_row, y - yc);
  }
  sc.n_band = nb;
  sc.n_ring = nr;
}

template void classifyBand<uint8_t>(const cv::Mat&, const cv::Mat&, const RimEllipse&, int, int,
                                    cv::Mat&, MeasureScratch&, PlaneFit&, PlaneFit&);
template void classifyBand<uint16_t>(const cv::Mat&, const cv::Mat&, const RimEllipse&, int, int,
                                     cv::Mat&, MeasureScratch&, PlaneFit&, PlaneFit&);

}  // namespace spancal::detail
