#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <set>

#include "calib/detect/circle_grid_detector.hpp"
#include "calib/render/disc_image.hpp"
#include "calib/render/render.hpp"
#include "tests/calib/render/rig.hpp"

namespace spancal {
namespace {

struct View {
  double distance_mm, tilt_rad, axis_rad, roll_rad;
};

cv::Mat renderView(const CircleGridTarget& tg, const Pose& T, int bits = 8, uint64_t seed = 5) {
  RenderOptions o;
  o.supersample = 8;  // identification only: exactness of the centres is tested elsewhere
  o.bit_depth = bits;
  o.noise_sigma = 2.0 * (bits == 16 ? 257 : 1);
  o.blur_sigma_px = 1.2;
  o.gain_x = 0.3;
  o.seed = seed;
  return render(testrig::referenceCamera(), T, sceneFromCircleGrid(tg), o);
}

// Every reported id must be the circle that is really there; returns how many were checked.
int checkIds(const CircleGridDetection& d, const CircleGridTarget& tg, const Pose& T) {
  const CameraIntrinsics cam = testrig::referenceCamera();
  std::set<int> seen;
  for (const auto& c : d.circles) {
    EXPECT_TRUE(seen.insert(c.id).second) << "id " << c.id << " reported twice";
    const auto& tc = tg.circle(c.id);
    const DiscImage gt = imageOfDisc(cam, T, {tc.centre_target, tc.diameter_mm});
    EXPECT_LT((c.centre_px - gt.centroid_px).norm(), 0.1) << "id " << c.id;
  }
  return static_cast<int>(seen.size());
}

TEST(CircleGrid, FindsAndNamesEveryCircleUpToFiftyDegrees) {
  const View views[] = {
      {800, 0.0, 0.0, 0.0},  {740, 0.87, 0.3, 0.5},  {850, 0.87, 1.8, 2.5},
      {760, 0.6, -0.7, 3.1}, {820, 0.75, 2.2, -1.2},
  };
  for (Polarity pol : {Polarity::WhiteOnBlack, Polarity::BlackOnWhite}) {
    CircleGridTargetConfig cfg;
    cfg.polarity = pol;
    const CircleGridTarget tg(cfg);
    int k = 0;
    for (const View& v : views) {
      const Pose T = testrig::targetPose(v.distance_mm, v.tilt_rad, v.axis_rad, v.roll_rad);
      const int bits = (k++ % 2) ? 16 : 8;
      const cv::Mat img = renderView(tg, T, bits);
      CircleGridDetectorOptions opt;
      if (k % 3 == 0) opt.camera = testrig::referenceCamera();  // with and without intrinsics
      const CircleGridDetection d = detectCircleGrid(img, tg, opt);
      // Circles cut by the image border are left out; all others are found.
      int inside = 0;
      for (const auto& c : tg.circles())
        inside += imageOfDisc(testrig::referenceCamera(), T, {c.centre_target, c.diameter_mm})
                      .inside_image;
      ASSERT_TRUE(d.found()) << d.reason << " (view " << k << ", " << inside << " inside)";
      EXPECT_GE(static_cast<int>(d.circles.size()), inside - 1) << "view " << k;
      EXPECT_EQ(checkIds(d, tg, T), static_cast<int>(d.circles.size()));
    }
  }
}

TEST(CircleGrid, SteepCloseViewsAreNamedRightOrRefused) {
  // A plate held freely in front of the camera (issue 24's free views): filling most of the
  // image, tilted 46°, its near circles twice the area of its far ones. The detector once took
  // the mirrored assignment of the markers for this view (the back of the plate, never seen):
  // 36 circles named wrongly by up to 780 px. The paper's camera 2 (Table 1).
  CameraIntrinsics cam;
  cam.width = 1282, cam.height = 1026;
  cam.fx = 1605.286, cam.fy = 1605.115, cam.cx = 635.909, cam.cy = 524.713;
  cam.dist.k1 = -0.07848, cam.dist.p1 = 0.00838;
  const CircleGridTarget tg{CircleGridTargetConfig{}};
  Pose T = Pose::Identity();
  const Eigen::Vector3d r(-0.517004, -0.620787, 0.071742);
  T.linear() = Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(-13.6296, -8.8857, 693.3562);
  RenderOptions o;
  o.supersample = 4, o.noise_sigma = 2, o.blur_sigma_px = 0.8, o.seed = 737292198;
  CircleGridDetectorOptions opt;
  opt.camera = cam;
  const CircleGridDetection d =
      detectCircleGrid(render(cam, T, sceneFromCircleGrid(tg), o), tg, opt);
  ASSERT_TRUE(d.found()) << d.reason;
  EXPECT_GE(d.circles.size(), 48u);
  for (const auto& c : d.circles) {
    const auto& tc = tg.circle(c.id);
    EXPECT_LT(
        (c.centre_px - imageOfDisc(cam, T, {tc.centre_target, tc.diameter_mm}).centroid_px).norm(),
        0.1)
        << "id " << c.id;
  }
  // Steep attitudes all round the plate with the reference camera: named right or refused.
  int found = 0;
  for (int k = 0; k < 8; ++k) {
    const Pose Tk = testrig::targetPose(640, 0.80, 0.4 + k * M_PI / 4, 0.3 * (k % 3 - 1));
    const CircleGridDetection dk = detectCircleGrid(renderView(tg, Tk, 8, 11 + k), tg);
    if (!dk.found()) continue;  // refusing is allowed (a marker at the border); a wrong name not
    ++found;
    EXPECT_EQ(checkIds(dk, tg, Tk), static_cast<int>(dk.circles.size())) << "view " << k;
  }
  EXPECT_GE(found, 3);
}

TEST(CircleGrid, OccludedCirclesAreLeftOutNotGuessed) {
  const CircleGridTarget tg{CircleGridTargetConfig{}};
  const Pose T = testrig::targetPose(800, 0.5, 0.4, 0.2);
  cv::Mat img = renderView(tg, T);
  const CameraIntrinsics cam = testrig::referenceCamera();
  // A dark bar over half of circle (2,2) and a grey patch over the whole of (6,5).
  const Eigen::Vector2d half = cam.project(T * tg.circle(tg.idOf(2, 2)).centre_target);
  cv::rectangle(img, cv::Rect(static_cast<int>(half.x()), static_cast<int>(half.y()) - 60, 80, 120),
                cv::Scalar(20), cv::FILLED);
  const Eigen::Vector2d full = cam.project(T * tg.circle(tg.idOf(6, 5)).centre_target);
  cv::circle(img, cv::Point(static_cast<int>(full.x()), static_cast<int>(full.y())), 45,
             cv::Scalar(60), cv::FILLED);
  const CircleGridDetection d = detectCircleGrid(img, tg);
  ASSERT_TRUE(d.found()) << d.reason;
  for (const auto& c : d.circles) {
    EXPECT_NE(c.id, tg.idOf(2, 2));
    EXPECT_NE(c.id, tg.idOf(6, 5));
  }
  EXPECT_EQ(d.circles.size(), 47u);
  EXPECT_EQ(checkIds(d, tg, T), 47);
}

TEST(CircleGrid, ClutterOutsideTheTargetIsIgnored) {
  const CircleGridTarget tg{CircleGridTargetConfig{}};
  const Pose T = testrig::targetPose(850, 0.3, 0.0, 0.4, 0, 0);
  cv::Mat img = renderView(tg, T);
  // Bright discs off the plate: larger than the markers, marker-sized, small-circle-sized.
  cv::circle(img, {60, 80}, 50, cv::Scalar(230), cv::FILLED);
  cv::circle(img, {1200, 120}, 30, cv::Scalar(220), cv::FILLED);
  cv::circle(img, {1230, 950}, 9, cv::Scalar(220), cv::FILLED);
  cv::circle(img, {50, 960}, 14, cv::Scalar(200), cv::FILLED);
  const CircleGridDetection d = detectCircleGrid(img, tg);
  ASSERT_TRUE(d.found()) << d.reason;
  EXPECT_GT(d.blobs_found, 49);
  EXPECT_EQ(d.circles.size(), 49u);
  EXPECT_EQ(checkIds(d, tg, T), 49);
}

TEST(CircleGrid, RefusesWithAReason) {
  const CircleGridTarget tg{CircleGridTargetConfig{}};
  const CameraIntrinsics cam = testrig::referenceCamera();
  {  // the corner marker (1, M) cut by the image border: 48 good circles, no orientation
    const Pose T = testrig::targetPose(820, 0.75, 2.6, -1.2);
    ASSERT_FALSE(
        imageOfDisc(cam, T, {tg.circle(tg.largeCornerId()).centre_target, 60}).inside_image);
    const CircleGridDetection d = detectCircleGrid(renderView(tg, T), tg);
    EXPECT_EQ(d.refusal, GridRefusal::OrientationAmbiguous) << d.reason;
    EXPECT_NE(d.reason.find("orientation"), std::string::npos);
  }
  {  // nothing there
    cv::Mat img(cam.height, cam.width, CV_8U, cv::Scalar(30));
    cv::circle(img, {300, 300}, 20, cv::Scalar(200), cv::FILLED);
    const CircleGridDetection d = detectCircleGrid(img, tg);
    EXPECT_EQ(d.refusal, GridRefusal::TargetAbsent) << d.reason;
    EXPECT_NE(d.reason.find("target absent"), std::string::npos);
    EXPECT_TRUE(d.circles.empty());
  }
  const Pose T = testrig::targetPose(800, 0.4, 0.2, 0.3);
  auto cover = [&](cv::Mat& img, int id) {
    const Eigen::Vector2d p = cam.project(T * tg.circle(id).centre_target);
    const int r = tg.circle(id).kind == CircleKind::Large ? 72 : 40;
    cv::circle(img, cv::Point(static_cast<int>(p.x()), static_cast<int>(p.y())), r, cv::Scalar(20),
               cv::FILLED);
  };
  {  // the X-axis marker hidden: orientation cannot be told
    cv::Mat img = renderView(tg, T);
    cover(img, tg.largeOnXAxisId());
    const CircleGridDetection d = detectCircleGrid(img, tg);
    EXPECT_EQ(d.refusal, GridRefusal::OrientationAmbiguous) << d.reason;
    EXPECT_TRUE(d.circles.empty());
  }
  {  // only the markers, the origin and a few neighbours left
    cv::Mat img = renderView(tg, T);
    for (const auto& c : tg.circles()) {
      const bool keep = c.kind != CircleKind::Normal || (c.i == 4 && std::abs(c.j - 4) == 1) ||
                        (c.j == 4 && c.i >= 5);
      if (!keep) cover(img, c.id);
    }
    CircleGridDetectorOptions opt;
    opt.min_circles = 12;
    const CircleGridDetection d = detectCircleGrid(img, tg, opt);
    EXPECT_EQ(d.refusal, GridRefusal::TooFewCircles) << d.reason;
    EXPECT_NE(d.reason.find("too few"), std::string::npos);
  }
}

}  // namespace
}  // namespace spancal
