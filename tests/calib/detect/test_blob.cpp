#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "calib/core/error.hpp"
#include "calib/detect/blob.hpp"
#include "calib/detect/ellipse_fit.hpp"
#include "calib/render/disc_image.hpp"
#include "calib/render/render.hpp"
#include "tests/calib/render/rig.hpp"

namespace spancal {
namespace {

TEST(EllipseFit, RecoversAKnownEllipseAndRejectsALine) {
  std::vector<Eigen::Vector2d> pts;
  const Eigen::Vector2d c(412.3, -17.9);
  const double a = 40, b = 13, th = 0.7;
  for (int k = 0; k < 50; ++k) {
    const double t = 2 * M_PI * k / 50;
    const Eigen::Vector2d e(a * std::cos(t), b * std::sin(t));
    pts.push_back(c + Eigen::Rotation2Dd(th) * e);
  }
  const auto fit = fitEllipse(pts);
  ASSERT_TRUE(fit);
  EXPECT_NEAR((fit->centre - c).norm(), 0, 1e-8);
  EXPECT_LT(fit->rms_residual, 1e-8);
  std::vector<Eigen::Vector2d> line;
  for (int k = 0; k < 20; ++k) line.emplace_back(k, 2 * k + 1);
  EXPECT_FALSE(fitEllipse(line));
}

struct Scores {
  int matched = 0;
  double rms = 0, max = 0;
  double predicted_rms = 0;
};

// Detected centres against the exact area centroid of each disc image.
Scores score(const std::vector<Blob>& blobs, const CircleGridTarget& tg, const Pose& T) {
  const CameraIntrinsics cam = testrig::referenceCamera();
  Scores s;
  double s2 = 0, p2 = 0;
  for (const auto& c : tg.circles()) {
    const DiscImage gt = imageOfDisc(cam, T, {c.centre_target, c.diameter_mm});
    const Blob* best = nullptr;
    double bd = 2.0;  // px: anything further is not this disc
    for (const auto& b : blobs)
      if ((b.centre_px - gt.centroid_px).norm() < bd) {
        bd = (b.centre_px - gt.centroid_px).norm();
        best = &b;
      }
    if (!best) continue;
    ++s.matched;
    s2 += bd * bd;
    s.max = std::max(s.max, bd);
    p2 += 2 * best->centre_sigma_px * best->centre_sigma_px;
  }
  s.rms = std::sqrt(s2 / std::max(1, s.matched));
  s.predicted_rms = std::sqrt(p2 / std::max(1, s.matched));
  return s;
}

struct Frame {
  CircleGridTarget target{CircleGridTargetConfig{}};
  Pose T;
  cv::Mat image;
};

Frame renderFrame(Polarity pol, int bits, double noise, double blur, double tilt) {
  Frame f;
  CircleGridTargetConfig cfg;
  cfg.polarity = pol;
  f.target = CircleGridTarget(cfg);
  f.T = testrig::targetPose(800, tilt, 0.3, 0.1, 10, -20);
  RenderOptions o;
  o.bit_depth = bits;
  o.noise_sigma = noise * (bits == 16 ? 257 : 1);  // the same noise relative to full scale
  o.blur_sigma_px = blur;
  o.gain_x = 0.4;  // uneven light: gain 0.65 to 1.35 across the image
  o.gain_y = -0.3;
  o.seed = 11;
  // Levels kept below saturation under the gain (a clipped rim is no longer linear in
  // coverage, and no centre estimator can undo that).
  PlanarScene scene = sceneFromCircleGrid(f.target);
  if (pol == Polarity::WhiteOnBlack)
    scene.disc_level = 0.65;
  else
    scene.plate_level = 0.65;
  f.image = render(testrig::referenceCamera(), f.T, scene, o);
  return f;
}

TEST(DetectBlobs, GreyMomentsAreExactOnANoiseFreeImageAndBeatTheEdgeEllipse) {
  const Frame f = renderFrame(Polarity::WhiteOnBlack, 16, 0, 1.0, 0.8);
  BlobOptions mo, eo;
  mo.method = CentreMethod::GreyMoments;
  eo.method = CentreMethod::EdgeEllipse;
  const Scores m = score(detectBlobs(f.image, Polarity::WhiteOnBlack, mo), f.target, f.T);
  const Scores e = score(detectBlobs(f.image, Polarity::WhiteOnBlack, eo), f.target, f.T);
  EXPECT_EQ(m.matched, 49);
  EXPECT_EQ(e.matched, 49);
  // Renderer supersampling (16×16) limits the truth to ~0.001 px.
  EXPECT_LT(m.rms, 0.002);
  EXPECT_LT(m.max, 0.005);
  // The mid-level contour of a blurred, distorted disc image is not an exact ellipse around
  // the area centroid: the edge ellipse carries a systematic error of several 0.001 px.
  EXPECT_GT(e.rms, 2 * m.rms);
}

TEST(DetectBlobs, NoisyBlurredUnevenlyLitFramesStayWithinAHundredthOfAPixel) {
  for (Polarity pol : {Polarity::WhiteOnBlack, Polarity::BlackOnWhite}) {
    for (int bits : {8, 16}) {
      const Frame f = renderFrame(pol, bits, 2.0, 1.5, 0.8);
      const auto blobs = detectBlobs(f.image, pol, BlobOptions{});  // default: EdgeEllipse
      const Scores s = score(blobs, f.target, f.T);
      EXPECT_EQ(s.matched, 49) << "bits " << bits;
      EXPECT_LT(s.rms, 0.015) << "bits " << bits;
      EXPECT_LT(s.max, 0.05) << "bits " << bits;
      // The predicted 1σ follows the observed scatter (within a factor of two).
      EXPECT_GT(s.predicted_rms, 0.5 * s.rms);
      EXPECT_LT(s.predicted_rms, 2.0 * s.rms);
      for (const auto& b : blobs) {
        EXPECT_NEAR(b.blur_sigma_px, 1.5, 0.3);
        EXPECT_GT(b.edge_coverage, 0.95);
        EXPECT_LT(b.ellipse_residual_px, 0.2);
      }
    }
  }
}

TEST(DetectBlobs, RejectsImagesThatAreNotGreyEightOrSixteenBit) {
  EXPECT_THROW(detectBlobs(cv::Mat(100, 100, CV_32F, cv::Scalar(0)), Polarity::WhiteOnBlack, {}),
               InputError);
  EXPECT_THROW(detectBlobs(cv::Mat(100, 100, CV_8UC3, cv::Scalar(0)), Polarity::WhiteOnBlack, {}),
               InputError);
  EXPECT_THROW(detectBlobs(cv::Mat(), Polarity::WhiteOnBlack, {}), InputError);
}

TEST(DetectBlobs, FlatImageHasNoBlobs) {
  cv::Mat flat(200, 300, CV_8U, cv::Scalar(80));
  cv::RNG rng(3);
  cv::Mat noise(flat.size(), CV_8U);
  rng.fill(noise, cv::RNG::NORMAL, 0, 3);
  flat += noise;
  EXPECT_TRUE(detectBlobs(flat, Polarity::WhiteOnBlack, {}).empty());
}

}  // namespace
}  // namespace spancal
