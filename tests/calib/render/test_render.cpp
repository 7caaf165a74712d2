#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>

#include "calib/core/error.hpp"
#include "calib/geometry/disc_projection.hpp"
#include "calib/render/disc_image.hpp"
#include "calib/render/render.hpp"
#include "tests/calib/render/rig.hpp"

namespace spancal {
namespace {

// One bright disc (level 1) on a black plate (0), so the 16-bit grey levels / 65535 are the
// coverage of each pixel.
PlanarScene oneDisc(double diameter_mm, Eigen::Vector3d centre = Eigen::Vector3d::Zero()) {
  PlanarScene s;
  s.discs.push_back({centre, diameter_mm});
  s.plate_mm = Eigen::AlignedBox2d(Eigen::Vector2d(-400, -400), Eigen::Vector2d(400, 400));
  s.background_level = 0;
  s.plate_level = 0;
  s.disc_level = 1;
  return s;
}

struct Moments {
  double area = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
};
Moments coverageMoments(const cv::Mat& img16) {
  Moments m;
  for (int v = 0; v < img16.rows; ++v)
    for (int u = 0; u < img16.cols; ++u) {
      const double w = img16.at<uint16_t>(v, u) / 65535.0;
      m.area += w;
      m.centroid += w * Eigen::Vector2d(u, v);
    }
  m.centroid /= m.area;
  return m;
}

RenderOptions exact16() {
  RenderOptions o;
  o.supersample = 16;
  o.bit_depth = 16;
  return o;
}

TEST(Render, LargeDiscCoverageMatchesAnalyticArea) {
  // Fronto-parallel, no distortion: the image is a circle of radius f r / z exactly.
  CameraIntrinsics cam = testrig::referenceCamera();
  cam.dist = {};
  cam.skew = 0;
  cam.fy = cam.fx;
  const double z = 800, d = 200;
  const cv::Mat img = render(cam, testrig::targetPose(z, 0), oneDisc(d), exact16());
  const double r_px = cam.fx * d / 2 / z;
  const double analytic = M_PI * r_px * r_px;  // ≈ 126 000 px²
  const Moments m = coverageMoments(img);
  // Supersampling 16×16 leaves a random coverage error of order 1/256 per rim pixel;
  // summed over ~1300 rim pixels that is ~0.1 px² (1e-6 relative). Half a pixel of rim
  // misplacement would be ~600 px².
  EXPECT_NEAR(m.area, analytic, 0.5);
  EXPECT_NEAR(m.centroid.x(), cam.cx, 1e-4);
  EXPECT_NEAR(m.centroid.y(), cam.cy, 1e-4);
}

TEST(Render, TiltedDistortedDiscMatchesIntegratedImage) {
  const CameraIntrinsics cam = testrig::referenceCamera();
  const Pose T = testrig::targetPose(760, 0.8, 0.4, 0.2, -60, 40);
  for (double blur : {0.0, 1.2}) {
    for (const Eigen::Vector3d& c :
         {Eigen::Vector3d(150, -120, 0), Eigen::Vector3d(-180, 180, 0)}) {
      const Disc disc{c, 30};
      PlanarScene s = oneDisc(disc.diameter_mm, disc.centre_target);
      RenderOptions o = exact16();
      o.blur_sigma_px = blur;
      const cv::Mat img = render(cam, T, s, o);
      const DiscImage truth = imageOfDisc(cam, T, disc);
      ASSERT_TRUE(truth.inside_image);
      const Moments m = coverageMoments(img);
      EXPECT_NEAR(m.area / truth.area_px, 1.0, 2e-4) << "blur " << blur;
      EXPECT_NEAR(m.centroid.x(), truth.centroid_px.x(), 2e-3) << "blur " << blur;
      EXPECT_NEAR(m.centroid.y(), truth.centroid_px.y(), 2e-3) << "blur " << blur;
      // The area centroid is measurably not the projected centre (perspective bias).
      EXPECT_GT((truth.centroid_px - truth.centre_projection_px).norm(), 0.05);
    }
  }
}

TEST(Render, IntegratedCentroidAgreesWithContourIntegral) {
  // Two independent quadratures of the same quantity: ours over the disc area, calib/geometry's
  // Green's-theorem contour integral.
  const CameraIntrinsics cam = testrig::referenceCamera();
  const Pose T = testrig::targetPose(740, 0.85, 1.0, -0.3, 30, -20);
  const auto lin = cam.linearArray();
  const auto dist = cam.dist.asArray();
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = T.linear();
  const Eigen::Vector3d t = T.translation();
  for (const Eigen::Vector3d& c : {Eigen::Vector3d(180, 0, 0), Eigen::Vector3d(-120, 60, 0)}) {
    const DiscImage di = imageOfDisc(cam, T, {c, 60});
    Eigen::Vector2d g;
    discImageCentroid(lin.data(), dist.data(), R.data(), t.data(), c.x(), c.y(), 60.0, g.data(),
                      32);
    EXPECT_NEAR((di.centroid_px - g).norm(), 0, 1e-7);
  }
}

TEST(Render, SeedReproducesAndNoiseHasRequestedSigma) {
  const CameraIntrinsics cam = testrig::referenceCamera();
  PlanarScene s = oneDisc(30);
  s.plate_level = 0.3;
  RenderOptions o;
  o.noise_sigma = 2.0;
  o.seed = 42;
  const Pose T = testrig::targetPose(800, 0.3);
  const cv::Mat a = render(cam, T, s, o), b = render(cam, T, s, o);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0);
  o.seed = 43;
  const cv::Mat c = render(cam, T, s, o);
  EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 0);
  // A flat patch of plate: mean 0.3·255, standard deviation 2 (quantisation adds 1/12).
  cv::Scalar mean, sd;
  cv::meanStdDev(a(cv::Rect(20, 20, 200, 200)), mean, sd);
  EXPECT_NEAR(mean[0], 0.3 * 255, 0.1);
  EXPECT_NEAR(sd[0], std::sqrt(4.0 + 1.0 / 12), 0.05);
}

TEST(Render, OffPlateAndBehindCameraGetBackground) {
  const CameraIntrinsics cam = testrig::referenceCamera();
  PlanarScene s = oneDisc(30);
  s.plate_mm = Eigen::AlignedBox2d(Eigen::Vector2d(-50, -50), Eigen::Vector2d(50, 50));
  s.background_level = 0.5;
  s.plate_level = 0.1;
  RenderOptions o;
  const cv::Mat img = render(cam, testrig::targetPose(800, 0), s, o);
  EXPECT_EQ(img.at<uint8_t>(10, 10), 128);        // off the plate
  EXPECT_EQ(img.at<uint8_t>(542, 623 + 60), 26);  // plate, 0.1·255 = 25.5 → 26
  // The plate behind the camera: nothing of it may appear.
  Pose behind = testrig::targetPose(-800, 0);
  const cv::Mat back = render(cam, behind, s, o);
  double lo = 0, hi = 0;
  cv::minMaxLoc(back, &lo, &hi);
  EXPECT_EQ(lo, 128);
  EXPECT_EQ(hi, 128);
}

TEST(Render, RejectsBadOptions) {
  const CameraIntrinsics cam = testrig::referenceCamera();
  RenderOptions o;
  o.bit_depth = 12;
  EXPECT_THROW(render(cam, testrig::targetPose(800, 0), oneDisc(30), o), InputError);
  o = {};
  PlanarScene s = oneDisc(30, Eigen::Vector3d(0, 0, 1));
  EXPECT_THROW(render(cam, testrig::targetPose(800, 0), s, o), InputError);
}

}  // namespace
}  // namespace spancal
