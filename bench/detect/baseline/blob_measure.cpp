// Frozen copy of calib/detect/blob_measure.cpp at commit 64ced65 (before issue 23), moved to
// namespace spancal::baseline: the A/B reference that bench_detect and bench_detect_accuracy time
// and score against the product detector in the same run. Not product code; do not edit.
#include "bench/detect/baseline/blob_measure.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "bench/detect/baseline/baseline.hpp"

namespace spancal::baseline::detail {

namespace {

// Least-squares plane a + b·x + c·y over pixels (x, y relative to the window centre), from
// running sums.
struct PlaneFit {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0, si = 0, sxi = 0, syi = 0, sii = 0;
  void add(double x, double y, double i, double w = 1) {  // w = −1 removes a pixel
    n += w;
    sx += w * x;
    sy += w * y;
    sxx += w * (x * x);
    sxy += w * (x * y);
    syy += w * (y * y);
    si += w * i;
    sxi += w * (x * i);
    syi += w * (y * i);
    sii += w * (i * i);
  }
  Eigen::Matrix3d normal() const {
    Eigen::Matrix3d N;
    N << n, sx, sy, sx, sxx, sxy, sy, sxy, syy;
    return N;
  }
  // Plane when it is well conditioned, otherwise the mean (a flat fit).
  Eigen::Vector3d solve() const {
    if (n >= 30) {
      const Eigen::LDLT<Eigen::Matrix3d> ldlt(normal());
      if (ldlt.info() == Eigen::Success && ldlt.rcond() > 1e-9)
        return ldlt.solve(Eigen::Vector3d(si, sxi, syi));
    }
    return Eigen::Vector3d(si / n, 0, 0);
  }
  double rms(const Eigen::Vector3d& p) const {  // residual RMS via the normal equations
    const double ss = sii - 2 * p.dot(Eigen::Vector3d(si, sxi, syi)) + p.dot(normal() * p);
    return std::sqrt(std::max(0.0, ss) / std::max(1.0, n - 3));
  }
};

// Count, Σ x and Σ x² of the columns x of one row whose grey level lies beyond the threshold
// and which no other component covers. Integer sums: the compiler vectorises an integer
// reduction (a floating-point one it may not reorder); Acc = int32_t while Σ x² < 2³¹.
struct RunSums {
  int64_t n = 0, x = 0, xx = 0;
};
template <typename Acc>
RunSums beyondThreshold(const float* iv, const uint8_t* ov, int width, float thr, bool bright) {
  Acc n = 0, sx = 0, sxx = 0;
  if (bright) {
    for (int x = 0; x < width; ++x) {
      const Acc on = static_cast<Acc>((ov[x] == 0) & (iv[x] > thr));
      n += on;
      sx += on * x;
      sxx += on * x * x;
    }
  } else {
    for (int x = 0; x < width; ++x) {
      const Acc on = static_cast<Acc>((ov[x] == 0) & (iv[x] < thr));
      n += on;
      sx += on * x;
      sxx += on * x * x;
    }
  }
  return {n, sx, sxx};
}

// The element of rank k (0-based) of non-negative values: what std::nth_element puts at k,
// found in linear time by first counting the values into bins (monotone in the value), then
// selecting among the few in the bin that holds rank k. The background fit takes a median of
// ~1000 residuals per blob and pass; this is ~3× cheaper than nth_element over all of them.
float elementOfRank(const std::vector<float>& v, size_t k, std::vector<float>& scratch) {
  constexpr int kBins = 256;
  const float top = *std::max_element(v.begin(), v.end());
  if (!(top > 0)) return top;
  const float scale = static_cast<float>(kBins) / top;
  auto bin = [&](float x) { return std::min(kBins - 1, static_cast<int>(x * scale)); };
  std::array<size_t, kBins> count{};
  for (const float x : v) ++count[static_cast<size_t>(bin(x))];
  size_t below = 0;
  int b = 0;
  while (below + count[static_cast<size_t>(b)] <= k) below += count[static_cast<size_t>(b++)];
  scratch.clear();
  for (const float x : v)
    if (bin(x) == b) scratch.push_back(x);
  const auto kth = scratch.begin() + static_cast<std::ptrdiff_t>(k - below);
  std::nth_element(scratch.begin(), kth, scratch.end());
  return *kth;
}

// x, y ≥ 0 (callers check), so truncation is the floor.
double bilinear(const cv::Mat& f, double x, double y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double ax = x - x0, ay = y - y0;
  const float* r0 = f.ptr<float>(y0);
  const float* r1 = f.ptr<float>(y0 + 1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) +
         ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
}

}  // namespace

namespace {

// The moment measurement for one band half-width.
struct BandMoments {
  int band = 0;
  cv::Mat cls;           // 1 core (coverage 1), 2 band (measured), 3 background ring, 0 ignored
  Eigen::Vector3d B, F;  // background / foreground planes in window coordinates
  double noise = 0;      // robust RMS residual of the background plane
  double s0 = 0;         // Σ coverage
  Eigen::Vector2d c;     // centroid (window coordinates relative to the window centre)
  Eigen::Matrix2d S;     // central second moments
  std::vector<Eigen::Vector3f> band_px;  // (x, y, I) of the measured band pixels
};

// Rim model for the classification: the ellipse f(d) = d^T Q d − 1 = 0 around c (window
// coordinates relative to the window centre), d = p − c. The distance of a pixel to the rim is
// taken to first order, f / |∇f| (Sampson): exact on the rim, and off it too large inside and
// too small outside by (R ± δ)/(2R ∓ …) — a fraction of a pixel across the band, always
// erring towards measuring a pixel rather than assuming its coverage. Compared squared, so no
// square root per pixel.
struct RimEllipse {
  Eigen::Vector2d c;
  Eigen::Matrix2d Q;
};

// Core pixels of one row: Σ1, Σx, Σx², ΣI, ΣxI, ΣI² (x half-integer, I integer: exact sums).
struct RowSums {
  double n = 0, x = 0, xx = 0, i = 0, xi = 0, ii = 0;
};

struct RowGeometry {
  double q00, q01, q11, b2, r2;  // rim ellipse matrix, squared band and band + ring widths
  double xc, rim_cx, dy;         // window centre column, rim centre x, row offset from the rim
  float py;                      // row offset from the window centre
};

// Columns [xa, xb) known to be core unless another component covers them.
// Columns [xa, xb) known to be core unless another component covers them. Integer sums in
// column indices (grey levels are integers; the compiler vectorises integer reductions),
// moved to coordinates about the window centre: exact, as the per-pixel sums were.
// Acc = int32_t is enough for 8-bit images in windows narrower than 1800 px.
template <typename Acc>
void coreRun(int xa, int xb, double xc, const float* iv, const uint8_t* tv, uint8_t* kv,
             RowSums& out) {
  Acc n = 0, sx = 0, sxx = 0, si = 0, sxi = 0, sii = 0;
  for (int x = xa; x < xb; ++x) {
    const Acc mine = tv[x] == 0;
    kv[x] = static_cast<uint8_t>(mine);
    const Acc v = static_cast<Acc>(iv[x]) * mine;
    n += mine;
    sx += mine * x;
    sxx += mine * x * x;
    si += v;
    sxi += v * x;
    sii += v * v;
  }
  const auto dn = static_cast<double>(n), dsx = static_cast<double>(sx);
  const auto dsi = static_cast<double>(si);
  out.n += dn;
  out.x += dsx - dn * xc;
  out.xx += static_cast<double>(sxx) - 2 * xc * dsx + dn * xc * xc;
  out.i += dsi;
  out.xi += static_cast<double>(sxi) - xc * dsi;
  out.ii += static_cast<double>(sii);
}

// Exact classification of columns [xa, xb) of one row (Sampson distance to the rim ellipse).
void classifyRun(int xa, int xb, const RowGeometry& geo, const float* iv, const uint8_t* tv,
                 uint8_t* kv, RowSums& core, std::vector<Eigen::Vector3f>& band_px,
                 std::vector<Eigen::Vector3f>& ring_px) {
  const RowGeometry g = geo;  // locals: the uint8 stores below cannot alias them
  RowSums s;
  // f and ∇f/2 along the row by differences: f is quadratic in x, ∇f linear.
  const double dx0 = xa - g.xc - g.rim_cx;
  double gx = g.q00 * dx0 + g.q01 * g.dy, gy = g.q01 * dx0 + g.q11 * g.dy;
  double f = dx0 * gx + g.dy * gy - 1;
  double df = 2 * gx + g.q00;  // f(x + 1) − f(x)
  const double ddf = 2 * g.q00;
  for (int x = xa; x < xb; ++x, f += df, df += ddf, gx += g.q00, gy += g.q01) {
    const double f2 = f * f, g2 = 4 * (gx * gx + gy * gy);  // |∇f|²
    uint8_t c = 0;
    if (tv[x]) {
      c = 0;
    } else if (f2 <= g.b2 * g2) {
      c = 2;
      band_px.emplace_back(static_cast<float>(x - g.xc), g.py, iv[x]);
    } else if (f < 0) {
      c = 1;
      const double px = x - g.xc, v = iv[x];
      s.n += 1;
      s.x += px;
      s.xx += px * px;
      s.i += v;
      s.xi += px * v;
      s.ii += v * v;
    } else if (f2 <= g.r2 * g2) {
      c = 3;
      ring_px.emplace_back(static_cast<float>(x - g.xc), g.py, iv[x]);
    }
    kv[x] = c;
  }
  core.n += s.n;
  core.x += s.x;
  core.xx += s.xx;
  core.i += s.i;
  core.xi += s.xi;
  core.ii += s.ii;
}

bool bandMoments(const cv::Mat& I, const cv::Mat& other, const RimEllipse& rim, int band, int ring,
                 double full_scale, BandMoments& r) {
  const bool narrow_sums = full_scale <= 255 && I.cols < 1800;
  const double xc = I.cols / 2.0, yc = I.rows / 2.0;  // local origin (conditioning)
  r.band = band;
  r.cls.create(I.size(), CV_8U);
  // The band and ring hold about perimeter × width pixels: reserve that (growing the vectors
  // pixel by pixel cost ~5 % of the detection).
  const double semi_sum = std::sqrt(rim.Q.inverse().trace());  // √(a² + b²)
  const auto perimeter = static_cast<size_t>(2 * M_PI * semi_sum / std::sqrt(2.0)) + 8;
  r.band_px.clear();
  r.band_px.reserve(perimeter * static_cast<size_t>(2 * band + 2));
  PlaneFit ff;
  std::vector<Eigen::Vector3f> ring_px;  // (x, y, I) for the robust background fit
  ring_px.reserve(perimeter * static_cast<size_t>(ring + 2));
  const double q00 = rim.Q(0, 0), q01 = rim.Q(0, 1), q11 = rim.Q(1, 1);
  const double b2 = double(band) * band, r2 = double(band + ring) * (band + ring);
  // Rows are classified exactly only where the class is in doubt. With u = Q^½ d and λmax the
  // larger eigenvalue of Q, |∇f| = 2|Q d| ≤ 2√λmax |u|, so the Sampson distance is at least
  // (|u|² − 1) / (2√λmax |u|) outside and (1 − |u|²) / (2√λmax |u|) inside: pixels with
  // |u| beyond ρ_out are certainly ignored (0), pixels with |u| within ρ_in certainly core (1),
  // unless another component covers them. One pixel of margin absorbs rounding, so the result
  // equals classifying every pixel.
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
  for (int y = 0; y < I.rows; ++y) {
    const float* iv = I.ptr<float>(y);
    const uint8_t* tv = other.ptr<uint8_t>(y);
    uint8_t* kv = r.cls.ptr<uint8_t>(y);
    const double dy = y - yc - rim.c.y();
    // Core pixels enter the foreground plane through row sums (x half-integer, I integer: the
    // sums are exact, so the result equals the per-pixel accumulation).
    RowSums cs;
    int xo0 = 0, xo1 = I.cols - 1, xi0 = 0, xi1 = -1;
    if (bounded) {
      span(dy, rho_out, false, xo0, xo1);
      span(dy, rho_in, true, xi0, xi1);
      xo0 = std::max(xo0, 0);
      xo1 = std::min(xo1, I.cols - 1);
      xi0 = std::max(xi0, xo0);
      xi1 = std::min(xi1, xo1);
    }
    const RowGeometry g{q00, q01, q11, b2, r2, xc, rim.c.x(), dy, static_cast<float>(y - yc)};
    auto classify = [&](int xa, int xb) {
      classifyRun(xa, xb, g, iv, tv, kv, cs, r.band_px, ring_px);
    };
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
          coreRun<int32_t>(xi0, xi1 + 1, xc, iv, tv, kv, cs);
        else
          coreRun<int64_t>(xi0, xi1 + 1, xc, iv, tv, kv, cs);
        classify(xi1 + 1, xo1 + 1);
      }
    }
    const double py = y - yc;
    ff.n += cs.n;
    ff.sx += cs.x;
    ff.sy += cs.n * py;
    ff.sxx += cs.xx;
    ff.sxy += py * cs.x;
    ff.syy += cs.n * py * py;
    ff.si += cs.i;
    ff.sxi += cs.xi;
    ff.syi += py * cs.i;
    ff.sii += cs.ii;
  }
  if (ring_px.size() < 12 || ff.n < 4) return false;
  r.F = ff.solve();
  // Background: least squares, then twice more without the pixels beyond 4σ (a plate edge, the
  // off-plate background or a foreign object inside the ring would otherwise tilt the plane).
  // The sums are exact (half-integer coordinates, integer grey levels), so the fit without the
  // rejected pixels is the full fit minus theirs.
  PlaneFit fb;
  for (const auto& q : ring_px) fb.add(q.x(), q.y(), q.z());
  const PlaneFit all = fb;
  r.B = fb.solve();
  std::vector<float> res(ring_px.size()), sorted;
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t i = 0; i < ring_px.size(); ++i) {
      const auto& q = ring_px[i];
      res[i] = std::abs(q.z() - static_cast<float>(r.B(0) + r.B(1) * q.x() + r.B(2) * q.y()));
    }
    const double mad = 1.4826 * elementOfRank(res, res.size() / 2, sorted);
    const double lim = 4 * std::max(mad, 0.5);  // ≥ 2 grey levels: quantisation-only images
    PlaneFit g = all;
    for (size_t i = 0; i < ring_px.size(); ++i)
      if (!(res[i] <= lim)) g.add(ring_px[i].x(), ring_px[i].y(), ring_px[i].z(), -1);
    if (g.n < 12) return false;
    fb = g;
    r.B = fb.solve();
  }
  r.noise = fb.rms(r.B);

  // Core pixels count 1: their moments are the plane fit's coordinate sums.
  double s0 = ff.n, sx = ff.sx, sy = ff.sy, sxx = ff.sxx, sxy = ff.sxy, syy = ff.syy;
  for (const auto& q : r.band_px) {
    const double dx = q.x(), dy = q.y();
    const double bl = r.B(0) + r.B(1) * dx + r.B(2) * dy;
    const double w = (q.z() - bl) / (r.F(0) + r.F(1) * dx + r.F(2) * dy - bl);
    s0 += w;
    sx += w * dx;
    sy += w * dy;
    sxx += w * dx * dx;
    sxy += w * dx * dy;
    syy += w * dy * dy;
  }
  if (!(s0 > 0)) return false;
  r.s0 = s0;
  r.c = Eigen::Vector2d(sx / s0, sy / s0);
  r.S << sxx / s0 - r.c.x() * r.c.x(), sxy / s0 - r.c.x() * r.c.y(), sxy / s0 - r.c.x() * r.c.y(),
      syy / s0 - r.c.y() * r.c.y();
  return true;
}

// Blur of the blob from its moments: the image of a disc is (nearly) an ellipse, whose
// moments Σ_d satisfy det Σ_d = (A / 4π)²; blur σ and the pixel box (1/12) add s = σ² + 1/12
// to both eigenvalues, so s is the smaller root of (λ1 − s)(λ2 − s) = (A / 4π)².
double blurSigmaFromMoments(const Eigen::Matrix2d& S, double area) {
  const double tr = S.trace(), det = S.determinant(), q = area / (4 * M_PI);
  const double disc = tr * tr - 4 * (det - q * q);
  if (!(disc >= 0)) return 0;
  const double s = (tr - std::sqrt(disc)) / 2;
  return std::sqrt(std::max(0.0, s - 1.0 / 12));
}

}  // namespace

bool measureBlob(const cv::Mat& image, const cv::Mat& labels, const BlobSeed& seed,
                 Polarity polarity, const BlobOptions& o, double full_scale, Blob& out) {
  const int band_max = o.edge_band_px, ring = o.background_ring_px;
  const int m = band_max + ring + 1;
  const cv::Rect bb(2 * seed.bbox_half.x - 1, 2 * seed.bbox_half.y - 1,
                    2 * seed.bbox_half.width + 2, 2 * seed.bbox_half.height + 2);
  // The rim band must lie inside the image (a cut rim has no centroid); the background ring
  // may be clipped by the border.
  const cv::Rect inner(bb.x - 1, bb.y - 1, bb.width + 2, bb.height + 2);
  const cv::Rect img_rect(0, 0, image.cols, image.rows);
  if ((inner & img_rect) != inner) return false;
  const cv::Rect win = cv::Rect(bb.x - m, bb.y - m, bb.width + 2 * m, bb.height + 2 * m) & img_rect;
  cv::Mat I;
  image(win).convertTo(I, CV_32F);

  // Other components are excluded from every fit. The rim ellipse to start from: moments of
  // the pixels beyond the threshold (the mid level, so its boundary is near the rim).
  cv::Mat other(win.size(), CV_8U);
  const double xc0 = win.width / 2.0, yc0 = win.height / 2.0;
  const int W = win.width;  // local: the uint8 stores below cannot alias it
  std::vector<int> label_col(static_cast<size_t>(W));
  for (int x = 0; x < W; ++x)
    label_col[static_cast<size_t>(x)] = std::min(labels.cols - 1, (win.x + x) / 2);
  const bool bright = polarity == Polarity::WhiteOnBlack;
  // The tile threshold is a float, so comparing the (integer) grey levels in float is exact.
  const auto thr = static_cast<float>(seed.threshold);
  double n = 0, mx = 0, my = 0, mxx = 0, mxy = 0, myy = 0;
  int label_row = -1;
  for (int y = 0; y < win.height; ++y) {
    const float* iv = I.ptr<float>(y);
    uint8_t* ov = other.ptr<uint8_t>(y);
    // Labels are at half resolution: two rows share one label row.
    const int ly = std::min(labels.rows - 1, (win.y + y) / 2);
    if (ly == label_row) {
      std::copy(other.ptr<uint8_t>(y - 1), other.ptr<uint8_t>(y - 1) + W, ov);
    } else {
      const int* lv = labels.ptr<int>(ly);
      for (int x = 0; x < W; ++x) {
        const int lab = lv[label_col[static_cast<size_t>(x)]];
        ov[x] = lab != 0 && lab != seed.label ? 255 : 0;
      }
      label_row = ly;
    }
    // Row sums in integer column indices, moved to coordinates about the window centre: exact,
    // as per-pixel sums of the half-integer coordinates were.
    const RunSums rs = W < 1800 ? beyondThreshold<int32_t>(iv, ov, W, thr, bright)
                                : beyondThreshold<int64_t>(iv, ov, W, thr, bright);
    const auto cn = rs.n, cx = rs.x, cxx = rs.xx;
    const double dy = y - yc0, rn = static_cast<double>(cn), sx = static_cast<double>(cx);
    const double rx = sx - rn * xc0;
    const double rxx = static_cast<double>(cxx) - 2 * xc0 * sx + rn * xc0 * xc0;
    n += rn;
    mx += rx;
    my += rn * dy;
    mxx += rxx;
    mxy += rx * dy;
    myy += rn * dy * dy;
  }
  if (n < 6) return false;
  auto rimFrom = [](const Eigen::Vector2d& c, const Eigen::Matrix2d& S) {
    return RimEllipse{c, (4 * S).inverse()};
  };
  const Eigen::Vector2d c0(mx / n, my / n);
  Eigen::Matrix2d S0;
  S0 << mxx / n - c0.x() * c0.x(), mxy / n - c0.x() * c0.y(), mxy / n - c0.x() * c0.y(),
      myy / n - c0.y() * c0.y();
  if (!(S0.determinant() > 0)) return false;

  // First pass with the widest band, then — the band only has to hold the blurred rim,
  // 0.5 + 3σ, and every extra pixel adds noise — again with the band the blur needs, around
  // the rim the first pass measured (its moments with the blur removed). The edge ellipse
  // needs no second pass: its centre comes from the rim crossings, and of the moments it only
  // uses the levels B and F (fitted on the core and the ring, which the band width hardly
  // moves) and the moment ellipse to search around; the noise the wider band adds to the
  // moment centre does not reach it. Skipping the pass saves ~40 % of the measurement.
  const bool ellipse_centre = o.method == CentreMethod::EdgeEllipse;
  BandMoments bm;
  if (!bandMoments(I, other, rimFrom(c0, S0), band_max, ring, full_scale, bm)) return false;
  const double blur = blurSigmaFromMoments(bm.S, bm.s0);
  const int band = std::clamp(static_cast<int>(std::ceil(1.0 + 3 * blur)), 2, band_max);
  const double s_blur = blur * blur + 1.0 / 12;
  const Eigen::Matrix2d S1 = bm.S - s_blur * Eigen::Matrix2d::Identity();
  const RimEllipse rim1 = S1.determinant() > 0 ? rimFrom(bm.c, S1) : rimFrom(c0, S0);
  // The blurred rim (rim ellipse ± (0.5 + 2.5σ): beyond, coverage < 1 %) must lie inside the
  // image.
  const Eigen::Vector2d rim_c = Eigen::Vector2d(win.x + xc0, win.y + yc0) + rim1.c;
  const Eigen::Matrix2d S_rim = rim1.Q.inverse() / 4;
  const double skirt = 0.5 + 2.5 * blur;
  const double ex = 2 * std::sqrt(S_rim(0, 0)) + skirt, ey = 2 * std::sqrt(S_rim(1, 1)) + skirt;
  if (rim_c.x() - ex < -0.5 || rim_c.y() - ey < -0.5 || rim_c.x() + ex > image.cols - 0.5 ||
      rim_c.y() + ey > image.rows - 0.5)
    return false;
  if (!ellipse_centre && band < band_max &&
      !bandMoments(I, other, rim1, band, ring, full_scale, bm))
    return false;

  const double xc = win.width / 2.0, yc = win.height / 2.0;
  const Eigen::Vector3d& B = bm.B;
  const Eigen::Vector3d& F = bm.F;
  const Eigen::Vector2d& c = bm.c;
  const double contrast =
      std::abs((F(0) + F(1) * c.x() + F(2) * c.y()) - (B(0) + B(1) * c.x() + B(2) * c.y()));
  if (contrast < o.min_contrast * full_scale) return false;

  Blob& b = out;
  b = Blob{};
  b.area_px = bm.s0;
  b.centre_px = Eigen::Vector2d(win.x + xc, win.y + yc) + c;
  b.second_moments_px = bm.S;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(bm.S);
  const Eigen::Vector2d lam = es.eigenvalues().cwiseMax(0.0);
  b.semi_major_px = 2 * std::sqrt(lam(1));
  b.semi_minor_px = 2 * std::sqrt(lam(0));
  b.angle_rad = std::atan2(es.eigenvectors()(1, 1), es.eigenvectors()(0, 1));
  b.fill = b.area_px / (M_PI * b.semi_major_px * b.semi_minor_px);
  b.contrast = contrast;
  b.noise_sigma = bm.noise;
  b.blur_sigma_px = blur;
  b.bbox_px = bb;

  // Predicted centre noise: only band pixels carry noise, var(cx) = σ²/(F−B)² Σ (x−cx)² / A².
  // After the single (widest-band) pass of the edge ellipse, over the pixels of the band the
  // blur needs, as the second pass would have measured them.
  const bool narrow = ellipse_centre && band < bm.band;
  const double band2 = static_cast<double>(band) * band;
  const Eigen::Matrix2d& Q1 = rim1.Q;
  double vx = 0, vy = 0;
  for (const auto& q : bm.band_px) {
    if (narrow) {
      const Eigen::Vector2d dq = Eigen::Vector2d(q.x(), q.y()) - rim1.c;
      const Eigen::Vector2d g = Q1 * dq;
      const double f = dq.dot(g) - 1;
      if (f * f > band2 * 4 * g.squaredNorm()) continue;  // Sampson distance beyond the band
    }
    vx += (q.x() - c.x()) * (q.x() - c.x());
    vy += (q.y() - c.y()) * (q.y() - c.y());
  }
  b.centre_sigma_px = bm.noise / contrast / bm.s0 * std::sqrt((vx + vy) / 2);

  if (!(o.fit_ellipse || ellipse_centre)) return true;

  // Edge points: mid-level crossings along rays from the moment centre, searched ±band around
  // the moment ellipse x^T (4Σ)^-1 x = 1 (a shape check needs few rays; the centre many).
  if (!(lam(0) > 0)) return !ellipse_centre;
  const Eigen::Matrix2d Sinv = (4 * bm.S).inverse();
  const double perim =
      2 * M_PI *
      std::sqrt((b.semi_major_px * b.semi_major_px + b.semi_minor_px * b.semi_minor_px) / 2);
  const int rays = ellipse_centre ? std::clamp(static_cast<int>(perim), 32, 720) : 48;
  std::vector<Eigen::Vector2d> pts;
  pts.reserve(static_cast<size_t>(rays));
  const Eigen::Vector2d cl(xc + c.x(), yc + c.y());  // centre in window pixels
  const double x_end = win.width - 1, y_end = win.height - 1;
  const double B0 = B(0), B1 = B(1), B2 = B(2), F0 = F(0), F1 = F(1), F2 = F(2);
  const cv::Mat& cls = bm.cls;
  std::vector<double> w(static_cast<size_t>(4 * band + 2));  // ≥ n_samples of any ray
  std::vector<int8_t> state(w.size());                       // 0 unknown, 1 valid, −1 invalid
  // Ray directions by rotation (no sine per ray); the drift over ≤ 720 steps is ~1e-13.
  const double step = 2 * M_PI / rays;
  const Eigen::Rotation2Dd turn(step);
  Eigen::Vector2d d(std::cos(step / 2), std::sin(step / 2));
  for (int r = 0; r < rays; ++r, d = turn * d) {
    const double rp = 1 / std::sqrt(d.dot(Sinv * d));
    // Samples every 0.5 px over [rp − band, rp + band]; the edge point is the downward
    // mid-level crossing nearest rp. Walk out from rp and stop once no unseen interval can
    // hold a nearer crossing: ~5 samples a ray instead of 4·band + 1. The stretch searched
    // ends, in each direction, at the first sample off the image or outside the measured
    // region.
    const double s_first = std::max(0.0, rp - band);
    const int n_samples = static_cast<int>((rp + band - s_first) / 0.5) + 1;
    std::fill(state.begin(), state.end(), int8_t{0});
    auto valid = [&](int k) {
      if (k < 0 || k >= n_samples) return false;
      auto& st = state[static_cast<size_t>(k)];
      if (st == 0) {
        const double sk = s_first + 0.5 * k;
        const double px = cl.x() + sk * d.x(), py = cl.y() + sk * d.y();
        st = -1;
        if (px >= 0 && py >= 0 && px < x_end && py < y_end &&
            cls.ptr<uint8_t>(static_cast<int>(py))[static_cast<int>(px)] != 0) {
          const double dx = px - xc, dy = py - yc;
          const double bl = B0 + B1 * dx + B2 * dy, fl = F0 + F1 * dx + F2 * dy;
          w[static_cast<size_t>(k)] = (bilinear(I, px, py) - bl) / (fl - bl);
          st = 1;
        }
      }
      return st > 0;
    };
    double best_s = -1, best_d = std::numeric_limits<double>::infinity();
    // Interval k is [s_k, s_k+1]; test it and say whether the walk may go on past it.
    auto interval = [&](int k) {
      const double sa = s_first + 0.5 * k, sb = sa + 0.5;
      if (std::max({0.0, sa - rp, rp - sb}) > best_d) return false;  // nothing nearer beyond
      if (!valid(k) || !valid(k + 1)) return false;
      const double wa = w[static_cast<size_t>(k)], wb = w[static_cast<size_t>(k) + 1];
      if (wa >= 0.5 && wb < 0.5) {
        const double sc = sa + (wa - 0.5) / (wa - wb) * 0.5;
        if (std::abs(sc - rp) < best_d) {
          best_d = std::abs(sc - rp);
          best_s = sc;
        }
      }
      return true;
    };
    const int k0 = std::clamp(static_cast<int>((rp - s_first) / 0.5), 0, n_samples - 1);
    bool up = true, down = true;
    for (int j = 0; up || down; ++j) {
      if (up) up = interval(k0 + j);
      if (down && j > 0) down = interval(k0 - j);
    }
    if (best_s >= 0) pts.push_back(Eigen::Vector2d(win.x, win.y) + cl + best_s * d);
  }
  const auto fit = pts.size() >= static_cast<size_t>(rays) / 2 ? fitEllipse(pts) : std::nullopt;
  if (fit) {
    b.ellipse_centre_px = fit->centre;
    b.ellipse_residual_px = fit->rms_residual;
    b.edge_coverage = static_cast<double>(pts.size()) / rays;
  }
  if (ellipse_centre) {
    if (!fit) return false;
    b.centre_px = fit->centre;
  }
  return true;
}

}  // namespace spancal::baseline::detail
