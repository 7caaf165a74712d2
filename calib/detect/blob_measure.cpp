#include "calib/detect/blob_measure.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <vector>

#include "calib/detect/band_classify.hpp"
#include "calib/detect/ellipse_fit.hpp"

namespace spancal::detail {

namespace {

// Count, Σ x and Σ x² of the columns x of one row whose grey level lies beyond the threshold
// and which no other component covers. Integer levels and sums: "v > t" is "v > ⌊t⌋" and
// "v < t" is "v < ⌈t⌉", and the compiler vectorises an integer reduction (a floating-point
// one it may not reorder); Acc = int32_t while Σ x² < 2³¹.
struct RunSums {
  int64_t n = 0, x = 0, xx = 0;
};
// x² comes from a table (xx[x]) and is added under a mask: SSE2 has no 32-bit multiply.
template <typename T, typename Acc>
RunSums beyondThreshold(const T* iv, const uint8_t* ov, const Acc* xx, int width, int thr,
                        bool bright) {
  Acc n = 0, sx = 0, sxx = 0;
  if (bright) {
    for (int x = 0; x < width; ++x) {
      const Acc on = -static_cast<Acc>((ov[x] == 0) & (iv[x] > thr));
      n -= on;
      sx += on & x;
      sxx += on & xx[x];
    }
  } else {
    for (int x = 0; x < width; ++x) {
      const Acc on = -static_cast<Acc>((ov[x] == 0) & (iv[x] < thr));
      n -= on;
      sx += on & x;
      sxx += on & xx[x];
    }
  }
  return {n, sx, sxx};
}

// The element of rank k (0-based) of non-negative values: what std::nth_element puts at k,
// found in linear time by first counting the values into bins (monotone in the value), then
// selecting among the few in the bin that holds rank k. The background fit takes a median of
// ~1000 residuals per blob and pass; this is ~3× cheaper than nth_element over all of them.
float elementOfRank(const float* v, size_t n, size_t k, std::vector<float>& scratch) {
  constexpr int kBins = 256;
  const float top = *std::max_element(v, v + n);
  if (!(top > 0)) return top;
  const float scale = static_cast<float>(kBins) / top;
  auto bin = [&](float x) { return std::min(kBins - 1, static_cast<int>(x * scale)); };
  std::array<size_t, kBins> count{};
  for (size_t i = 0; i < n; ++i) ++count[static_cast<size_t>(bin(v[i]))];
  size_t below = 0;
  int b = 0;
  while (below + count[static_cast<size_t>(b)] <= k) below += count[static_cast<size_t>(b++)];
  scratch.clear();
  for (size_t i = 0; i < n; ++i)
    if (bin(v[i]) == b) scratch.push_back(v[i]);
  const auto kth = scratch.begin() + static_cast<std::ptrdiff_t>(k - below);
  std::nth_element(scratch.begin(), kth, scratch.end());
  return *kth;
}

// x, y ≥ 0 (callers check), so truncation is the floor.
template <typename T>
double bilinear(const cv::Mat& f, double x, double y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double ax = x - x0, ay = y - y0;
  const T* r0 = f.ptr<T>(y0);
  const T* r1 = f.ptr<T>(y0 + 1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) +
         ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
}

// The moment measurement for one band half-width. The band pixels themselves are in the
// scratch (band_x, band_y, band_i).
struct BandMoments {
  int band = 0;
  cv::Mat cls;           // 1 core (coverage 1), 2 band (measured), 3 background ring, 0 ignored
  Eigen::Vector3d B, F;  // background / foreground planes in window coordinates
  double noise = 0;      // robust RMS residual of the background plane
  double s0 = 0;         // Σ coverage
  Eigen::Vector2d c;     // centroid (window coordinates relative to the window centre)
  Eigen::Matrix2d S;     // central second moments
};

template <typename T>
bool bandMoments(const cv::Mat& I, const cv::Mat& other, const RimEllipse& rim, int band, int ring,
                 MeasureScratch& sc, BandMoments& r) {
  r.band = band;
  if (sc.cls.size() < I.total()) sc.cls.resize(I.total());
  r.cls = cv::Mat(I.size(), CV_8U, sc.cls.data());
  PlaneFit ff, fb;  // foreground on the core, background on the ring
  classifyBand<T>(I, other, rim, band, ring, r.cls, sc, ff, fb);
  const size_t n_ring = sc.n_ring;
  if (n_ring < 12 || ff.n < 4) return false;
  r.F = ff.solve();
  // Background: least squares, then twice more without the pixels beyond 4σ (a plate edge, the
  // off-plate background or a foreign object inside the ring would otherwise tilt the plane).
  // The sums are exact (half-integer coordinates, integer grey levels), so the fit without the
  // rejected pixels is the full fit minus theirs.
  const PlaneFit all = fb;
  r.B = fb.solve();
  if (sc.res.size() < n_ring) sc.res.resize(n_ring);
  const float* rx = sc.ring_x.data();
  const float* ry = sc.ring_y.data();
  const float* ri = sc.ring_i.data();
  float* res = sc.res.data();
  const size_t rank = n_ring / 2;
  for (int pass = 0; pass < 2; ++pass) {
    const double b0 = r.B(0), b1 = r.B(1), b2 = r.B(2);
    int32_t top_bits = 0;  // largest residual: non-negative floats order as their bits
    for (size_t i = 0; i < n_ring; ++i) {
      res[i] = std::abs(ri[i] - static_cast<float>(b0 + b1 * rx[i] + b2 * ry[i]));
      int32_t bits;
      std::memcpy(&bits, &res[i], sizeof bits);
      top_bits = std::max(top_bits, bits);
    }
    float top;
    std::memcpy(&top, &top_bits, sizeof top);
    // The limit, 4 · max(1.4826 · median, 0.5), is ≥ 2 and ≥ 5.93 · median. When no residual
    // can exceed it, nothing is rejected and the median is not needed: when the largest is
    // ≤ 2, or when at most `rank` residuals lie below t = largest / 5.93 (so the median is
    // ≥ t). Noise alone passes the second test (median 0.67σ, largest ~3.5σ of ~2000).
    bool keep_all = false;
    if (std::isfinite(top)) {
      const float t = static_cast<float>(top / (4 * 1.4826) * (1 + 1e-6));
      size_t below = 0;
      for (size_t i = 0; i < n_ring; ++i) below += res[i] < t;
      keep_all = top <= 2 || below <= rank;
    }
    PlaneFit g = all;
    if (!keep_all) {
      const double mad = 1.4826 * elementOfRank(res, n_ring, rank, sc.sorted);
      const double lim = 4 * std::max(mad, 0.5);  // ≥ 2 grey levels: quantisation-only images
      for (size_t i = 0; i < n_ring; ++i)
        if (!(res[i] <= lim)) g.add(rx[i], ry[i], ri[i], -1);
    }
    if (g.n < 12) return false;
    fb = g;
    r.B = fb.solve();
  }
  r.noise = fb.rms(r.B);

  // Core pixels count 1: their moments are the plane fit's coordinate sums.
  double s0 = ff.n, sx = ff.sx, sy = ff.sy, sxx = ff.sxx, sxy = ff.sxy, syy = ff.syy;
  const double B0 = r.B(0), B1 = r.B(1), B2 = r.B(2), F0 = r.F(0), F1 = r.F(1), F2 = r.F(2);
  const float* bx = sc.band_x.data();
  const float* by = sc.band_y.data();
  const float* bi = sc.band_i.data();
  // Vectorised (the reduction reassociates: the sums move by rounding only, ~1e-16).
#pragma omp simd reduction(+ : s0, sx, sy, sxx, sxy, syy)
  for (size_t i = 0; i < sc.n_band; ++i) {
    const double dx = bx[i], dy = by[i];
    const double bl = B0 + B1 * dx + B2 * dy;
    const double w = (bi[i] - bl) / (F0 + F1 * dx + F2 * dy - bl);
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

// Other components are excluded from every fit: mark the window pixels whose (half-resolution)
// label is another component's. Labels are at half resolution, so each label row and column
// covers two of the window's.
void otherComponents(const cv::Mat& labels, const cv::Rect& win, int label, MeasureScratch& sc,
                     cv::Mat& other) {
  const int W = win.width;
  const auto area = static_cast<size_t>(win.area());
  if (sc.other.size() < area) sc.other.resize(area);
  other = cv::Mat(win.size(), CV_8U, sc.other.data());
  const int hx0 = win.x / 2, hx1 = std::min(labels.cols - 1, (win.x + W - 1) / 2);
  if (sc.other_half.size() < static_cast<size_t>(hx1 - hx0 + 1))
    sc.other_half.resize(static_cast<size_t>(hx1 - hx0 + 1));
  uint8_t* oh = sc.other_half.data();
  int label_row = -1;
  for (int y = 0; y < win.height; ++y) {
    uint8_t* ov = other.ptr<uint8_t>(y);
    const int ly = std::min(labels.rows - 1, (win.y + y) / 2);
    if (ly == label_row) {
      std::copy(ov - W, ov, ov);
      continue;
    }
    label_row = ly;
    const int* lv = labels.ptr<int>(ly) + hx0;
    int any = 0;
    for (int x = 0; x <= hx1 - hx0; ++x) {
      const int o = (lv[x] != 0) & (lv[x] != label);
      oh[x] = static_cast<uint8_t>(-o);
      any |= o;
    }
    if (!any) {  // the common case: no other component on this row
      std::fill(ov, ov + W, uint8_t{0});
      continue;
    }
    for (int x = 0; x < W; ++x) ov[x] = oh[std::min(hx1, (win.x + x) / 2) - hx0];
  }
}

template <typename T>
bool measure(const cv::Mat& image, const cv::Mat& labels, const BlobSeed& seed, Polarity polarity,
             const BlobOptions& o, double full_scale, MeasureScratch& sc, Blob& out) {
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
  const cv::Mat I = image(win);  // a view: the grey levels are read in their own type

  // The rim ellipse to start from: moments of the pixels beyond the threshold (the mid level,
  // so its boundary is near the rim).
  cv::Mat other;
  otherComponents(labels, win, seed.label, sc, other);
  const double xc0 = win.width / 2.0, yc0 = win.height / 2.0;
  const int W = win.width;
  const bool bright = polarity == Polarity::WhiteOnBlack;
  const double t = std::clamp(seed.threshold, -1e9, 1e9);  // ±FLT_MAX: a flat tile, "never"
  const int thr = static_cast<int>(bright ? std::floor(t) : std::ceil(t));
  double n = 0, mx = 0, my = 0, mxx = 0, mxy = 0, myy = 0;
  const int32_t* xx32 = nullptr;
  const int64_t* xx64 = nullptr;
  if (W < 1800) {
    sc.squares32.resize(static_cast<size_t>(W));
    for (int x = 0; x < W; ++x) sc.squares32[static_cast<size_t>(x)] = x * x;
    xx32 = sc.squares32.data();
  } else {
    sc.squares64.resize(static_cast<size_t>(W));
    for (int x = 0; x < W; ++x) sc.squares64[static_cast<size_t>(x)] = int64_t{x} * x;
    xx64 = sc.squares64.data();
  }
  for (int y = 0; y < win.height; ++y) {
    // Row sums in integer column indices, moved to coordinates about the window centre: exact,
    // as per-pixel sums of the half-integer coordinates were.
    const T* iv = I.ptr<T>(y);
    const uint8_t* ov = other.ptr<uint8_t>(y);
    const RunSums rs = W < 1800 ? beyondThreshold<T, int32_t>(iv, ov, xx32, W, thr, bright)
                                : beyondThreshold<T, int64_t>(iv, ov, xx64, W, thr, bright);
    const double dy = y - yc0, rn = static_cast<double>(rs.n), sx = static_cast<double>(rs.x);
    const double rx = sx - rn * xc0;
    const double rxx = static_cast<double>(rs.xx) - 2 * xc0 * sx + rn * xc0 * xc0;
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
  if (!bandMoments<T>(I, other, rimFrom(c0, S0), band_max, ring, sc, bm)) return false;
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
  if (!ellipse_centre && band < band_max && !bandMoments<T>(I, other, rim1, band, ring, sc, bm))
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
  const double lim2 = 4.0 * band * band;  // beyond the band: f² > band² |∇f|² (Sampson)
  const double q00 = rim1.Q(0, 0), q01 = rim1.Q(0, 1), q10 = rim1.Q(1, 0), q11 = rim1.Q(1, 1);
  const double r1x = rim1.c.x(), r1y = rim1.c.y(), cx = c.x(), cy = c.y();
  const float* bx = sc.band_x.data();
  const float* by = sc.band_y.data();
  double vx = 0, vy = 0;
#pragma omp simd reduction(+ : vx, vy)
  for (size_t i = 0; i < sc.n_band; ++i) {
    const double qx = bx[i], qy = by[i], dx = qx - r1x, dy = qy - r1y;
    const double gx = q00 * dx + q01 * dy, gy = q10 * dx + q11 * dy;
    const double f = dx * gx + dy * gy - 1;
    const bool keep = !narrow || !(f * f > lim2 * (gx * gx + gy * gy));
    vx += keep ? (qx - cx) * (qx - cx) : 0.0;
    vy += keep ? (qy - cy) * (qy - cy) : 0.0;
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
  std::vector<Eigen::Vector2d>& pts = sc.pts;
  pts.clear();
  const Eigen::Vector2d cl(xc + c.x(), yc + c.y());  // centre in window pixels
  const double x_end = win.width - 1, y_end = win.height - 1;
  const double B0 = B(0), B1 = B(1), B2 = B(2), F0 = F(0), F1 = F(1), F2 = F(2);
  const cv::Mat& cls = bm.cls;
  sc.w.resize(static_cast<size_t>(4 * band + 2));  // ≥ n_samples of any ray
  sc.state.resize(sc.w.size());                    // 0 unknown, 1 valid, −1 invalid
  double* w = sc.w.data();
  int8_t* state = sc.state.data();
  // Ray directions by rotation (no sine per ray); the drift over ≤ 720 steps is ~1e-13.
  const double step = 2 * M_PI / rays;
  const Eigen::Matrix2d turn = Eigen::Rotation2Dd(step).toRotationMatrix();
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
    std::fill(state, state + n_samples, int8_t{0});
    auto valid = [&](int k) {
      if (k < 0 || k >= n_samples) return false;
      int8_t& st = state[k];
      if (st == 0) {
        const double sk = s_first + 0.5 * k;
        const double px = cl.x() + sk * d.x(), py = cl.y() + sk * d.y();
        st = -1;
        if (px >= 0 && py >= 0 && px < x_end && py < y_end &&
            cls.ptr<uint8_t>(static_cast<int>(py))[static_cast<int>(px)] != 0) {
          const double dx = px - xc, dy = py - yc;
          const double bl = B0 + B1 * dx + B2 * dy, fl = F0 + F1 * dx + F2 * dy;
          w[k] = (bilinear<T>(I, px, py) - bl) / (fl - bl);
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
      const double wa = w[k], wb = w[k + 1];
      if (wa >= 0.5 && wb < 0.5) {
        const double sc_ = sa + (wa - 0.5) / (wa - wb) * 0.5;
        if (std::abs(sc_ - rp) < best_d) {
          best_d = std::abs(sc_ - rp);
          best_s = sc_;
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

}  // namespace

bool measureBlob(const cv::Mat& image, const cv::Mat& labels, const BlobSeed& seed,
                 Polarity polarity, const BlobOptions& o, double full_scale, MeasureScratch& sc,
                 Blob& out) {
  return image.depth() == CV_8U
             ? measure<uint8_t>(image, labels, seed, polarity, o, full_scale, sc, out)
             : measure<uint16_t>(image, labels, seed, polarity, o, full_scale, sc, out);
}

}  // namespace spancal::detail
