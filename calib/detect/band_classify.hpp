#pragma once
// Internal to calib/detect: which pixels of a blob's window the grey-moment measurement counts
// as core (coverage 1), measures (the band around the rim) or fits the background on (the ring
// beyond it), and the level sums of core and ring. Used by blob_measure.cpp; declared here so
// that tests/calib/detect can check the classification against a per-pixel double evaluation.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>

#include "calib/detect/blob_measure.hpp"

namespace spancal::detail {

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

// Pixels of one row: Σ1, Σx, Σx², ΣI, ΣxI, ΣI² (x about the window centre, half-integer or
// integer; I integer: every sum is exact in double).
struct RowSums {
  double n = 0, x = 0, xx = 0, i = 0, xi = 0, ii = 0;
};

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
  // The pixels of one row at offset py from their sums: exact, as adding each one was.
  void addRow(const RowSums& r, double py) {
    n += r.n;
    sx += r.x;
    sy += r.n * py;
    sxx += r.xx;
    sxy += py * r.x;
    syy += r.n * py * py;
    si += r.i;
    sxi += r.xi;
    syi += py * r.i;
    sii += r.ii;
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

// I: the window (CV_8U for T = uint8_t, CV_16U for uint16_t); other: CV_8U, non-zero where
// another component lies (class 0 there). Writes cls (CV_8U, I's size): 1 core (Sampson
// distance inside the rim beyond `band`), 2 band (within `band` of the rim), 3 ring (outside,
// within band + ring), 0 ignored. Fills sc.band_* and sc.ring_* with (x, y, I) of the band and
// ring pixels in row-major order, and adds the core and ring pixels to `core` and `ring_fit`.
// The distance is evaluated in single precision: a pixel within ~1e-6 px of a class boundary
// may fall on the other side than in double (tests/calib/detect/test_band_classify.cpp).
template <typename T>
void classifyBand(const cv::Mat& I, const cv::Mat& other, const RimEllipse& rim, int band, int ring,
                  cv::Mat& cls, MeasureScratch& sc, PlaneFit& core, PlaneFit& ring_fit);

}  // namespace spancal::detail
