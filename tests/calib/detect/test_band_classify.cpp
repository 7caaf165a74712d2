// The band classification of the grey-moment measurement (calib/detect/band_classify.hpp) runs
// in single precision and classifies per pixel only between two bounds; here it is checked
// against the Sampson distance of every pixel in double precision, on random rim ellipses.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <opencv2/core.hpp>

#include <cmath>
#include <random>

#include "calib/detect/band_classify.hpp"
#include "calib/detect/blob.hpp"
#include "calib/render/render.hpp"
#include "tests/calib/render/rig.hpp"

namespace spancal::detail {
namespace {

struct Reference {
  int cls = 0;
  double margin = 0;  // Sampson distance to the nearest class boundary (px)
};

// Class of one pixel from the Sampson distance in double precision (band_classify.hpp).
Reference referenceClass(const cv::Mat& I, const cv::Mat& other, const RimEllipse& rim, int band,
                         int ring, int x, int y) {
  const Eigen::Vector2d d(x - I.cols / 2.0 - rim.c.x(), y - I.rows / 2.0 - rim.c.y());
  const Eigen::Vector2d g = rim.Q * d;
  const double f = d.dot(g) - 1, s = std::abs(f) / (2 * g.norm());
  Reference r;
  r.margin = std::min(std::abs(s - band), std::abs(s - (band + ring)));
  if (other.at<uint8_t>(y, x))
    r.cls = 0;
  else if (s <= band)
    r.cls = 2;
  else if (f < 0)
    r.cls = 1;
  else if (s <= band + ring)
    r.cls = 3;
  return r;
}

template <typename T>
void checkRandomRims(int depth, int max_level) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  int pixels = 0, mismatched = 0;
  for (int trial = 0; trial < 150; ++trial) {
    const double a = 3 + 60 * u(rng), b = a * (0.3 + 0.7 * u(rng)), th = M_PI * u(rng);
    const int band = 2 + static_cast<int>(4 * u(rng)), ring = 2 + static_cast<int>(4 * u(rng));
    const int half_w = static_cast<int>(std::ceil(a)) + band + ring + 3;
    cv::Mat I(2 * half_w + 1 + trial % 2, 2 * half_w + 2 - trial % 2, depth);
    cv::randu(I, 0, max_level);
    cv::Mat other(I.size(), CV_8U, cv::Scalar(0));
    if (trial % 3 == 0)  // another component over part of the window
      other(cv::Rect(0, 0, I.cols / 3, I.rows / 2)).setTo(255);
    const Eigen::Matrix2d R = Eigen::Rotation2Dd(th).toRotationMatrix();
    const Eigen::Matrix2d Q =
        R * Eigen::Vector2d(1 / (a * a), 1 / (b * b)).asDiagonal() * R.transpose();
    const RimEllipse rim{Eigen::Vector2d(u(rng) - 0.5, u(rng) - 0.5), Q};

    cv::Mat cls(I.size(), CV_8U);
    MeasureScratch sc;
    PlaneFit core, ring_fit;
    classifyBand<T>(I, other, rim, band, ring, cls, sc, core, ring_fit);

    // Sums and lists from the classes classifyBand reported (exact: integer levels and
    // half-integer coordinates), and the classes against the double-precision reference.
    PlaneFit want_core, want_ring;
    size_t nb = 0, nr = 0;
    const double xc = I.cols / 2.0, yc = I.rows / 2.0;
    for (int y = 0; y < I.rows; ++y)
      for (int x = 0; x < I.cols; ++x) {
        const int c = cls.at<uint8_t>(y, x);
        const Reference ref = referenceClass(I, other, rim, band, ring, x, y);
        ++pixels;
        if (c != ref.cls) {
          ++mismatched;
          EXPECT_LT(ref.margin, 1e-4) << "trial " << trial << " pixel " << x << "," << y
                                      << ": class " << c << ", double precision " << ref.cls;
        }
        const double px = x - xc, py = y - yc, v = I.at<T>(y, x);
        if (c == 1) want_core.add(px, py, v);
        if (c == 3) want_ring.add(px, py, v);
        if (c == 2) {
          ASSERT_LT(nb, sc.n_band);
          EXPECT_EQ(sc.band_x[nb], px);
          EXPECT_EQ(sc.band_y[nb], py);
          EXPECT_EQ(sc.band_i[nb], v);
          ++nb;
        }
        if (c == 3) {
          ASSERT_LT(nr, sc.n_ring);
          EXPECT_EQ(sc.ring_x[nr], px);
          EXPECT_EQ(sc.ring_y[nr], py);
          EXPECT_EQ(sc.ring_i[nr], v);
          ++nr;
        }
      }
    EXPECT_EQ(nb, sc.n_band);
    EXPECT_EQ(nr, sc.n_ring);
    for (const auto& [got, want] : {std::pair{core, want_core}, std::pair{ring_fit, want_ring}}) {
      EXPECT_EQ(got.n, want.n);
      EXPECT_EQ(got.sx, want.sx);
      EXPECT_EQ(got.sy, want.sy);
      EXPECT_EQ(got.sxx, want.sxx);
      EXPECT_EQ(got.sxy, want.sxy);
      EXPECT_EQ(got.syy, want.syy);
      EXPECT_EQ(got.si, want.si);
      EXPECT_EQ(got.sxi, want.sxi);
      EXPECT_EQ(got.syi, want.syi);
      EXPECT_EQ(got.sii, want.sii);
    }
  }
  // Single precision may put a pixel on the other side of a boundary only when it lies within
  // 1e-4 px of it: a handful in the ~10⁶ pixels here.
  EXPECT_LE(mismatched, pixels / 100000) << mismatched << " of " << pixels;
  EXPECT_GT(pixels, 100000);
}

TEST(BandClassify, SinglePrecisionEqualsTheDoubleSampsonClassOnRandomRims8Bit) {
  checkRandomRims<uint8_t>(CV_8U, 256);
}

TEST(BandClassify, SinglePrecisionEqualsTheDoubleSampsonClassOnRandomRims16Bit) {
  checkRandomRims<uint16_t>(CV_16U, 65536);
}

}  // namespace
}  // namespace spancal::detail

namespace spancal {
namespace {

// The background ring's robust fit rejects a foreign speck (the median of the residuals is
// skipped only when no pixel could be rejected): a bright speck on the plate inside one
// circle's ring hardly moves that circle's grey-moment centre.
TEST(BackgroundRing, ASpeckInTheRingIsRejected) {
  CircleGridTargetConfig cfg;
  cfg.polarity = Polarity::BlackOnWhite;  // a bright speck on the plate is not segmented
  const CircleGridTarget tg(cfg);
  const Pose T = testrig::targetPose(800, 0.3, 0.3, 0.1, 10, -20);
  RenderOptions o;
  o.noise_sigma = 1.0;
  o.blur_sigma_px = 1.0;
  o.seed = 3;
  const cv::Mat clean = render(testrig::referenceCamera(), T, sceneFromCircleGrid(tg), o);
  BlobOptions bo;
  bo.method = CentreMethod::GreyMoments;
  const auto before = detectBlobs(clean, cfg.polarity, bo);
  ASSERT_GE(before.size(), 40u);
  int checked = 0;
  for (size_t k = 0; k < before.size(); k += 7) {
    const Blob& b = before[k];
    // 7 px beyond the rim along +x: inside the ring (band 5, ring 4).
    const double rx = 1 / std::sqrt((4 * b.second_moments_px).inverse()(0, 0));
    const cv::Point at(static_cast<int>(std::lround(b.centre_px.x() + rx + 7)),
                       static_cast<int>(std::lround(b.centre_px.y())));
    cv::Mat img = clean.clone();
    img(cv::Rect(at.x - 1, at.y - 1, 3, 3)) += cv::Scalar(80);
    const auto after = detectBlobs(img, cfg.polarity, bo);
    const Blob* same = nullptr;
    for (const auto& a : after)
      if ((a.centre_px - b.centre_px).norm() < 1) same = &a;
    ASSERT_NE(same, nullptr) << "blob " << k;
    EXPECT_LT((same->centre_px - b.centre_px).norm(), 0.002) << "blob " << k;
    ++checked;
  }
  EXPECT_GE(checked, 6);
}

}  // namespace
}  // namespace spancal
