// Operator guidance: placement findings (not seen, too few points, oblique, blurred, too
// close), coverage hints, and the image figures measured on rendered images of known blur.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "calib/core/error.hpp"
#include "calib/guidance/guidance.hpp"
#include "calib/guidance/image_figures.hpp"
#include "calib/render/planar_scene.hpp"
#include "calib/render/render.hpp"
#include "calib/target/circle_grid_target.hpp"

namespace spancal::guidance {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180;

// A 7x7 grid of image points around (u0, v0) with the given pitch.
ViewObservation gridView(const std::string& cam, double u0, double v0, double pitch = 40,
                         std::optional<Pose> pose = {}) {
  ViewObservation v;
  v.camera = cam;
  v.width = 1280;
  v.height = 1024;
  v.found = true;
  for (int j = 0; j < 7; ++j)
    for (int i = 0; i < 7; ++i) {
      v.ids.push_back(j * 7 + i);
      v.points_px.push_back({u0 + (i - 3) * pitch, v0 + (j - 3) * pitch});
    }
  v.T_cam_target = pose;
  return v;
}

Pose facing(double tilt_deg, double x_mm = 0) {
  return makePose({0, tilt_deg * kDegToRad, 0}, {x_mm, 0, 1000});
}

bool has(const PlacementAssessment& a, FindingKind k, const std::string& cam = "") {
  for (const auto& f : a.findings)
    if (f.kind == k && (cam.empty() || f.camera == cam)) return true;
  return false;
}

TEST(Guidance, ObliquityIsTheAngleBetweenNormalAndRay) {
  EXPECT_NEAR(obliquityDeg(facing(0)), 0, 1e-9);
  EXPECT_NEAR(obliquityDeg(facing(60)), 60, 1e-9);
  EXPECT_NEAR(obliquityDeg(facing(-30)), 30, 1e-9);
  // Off-axis target facing the camera's z axis: the ray is oblique, the plate is not facing it.
  EXPECT_NEAR(obliquityDeg(makePose({0, 0, 0}, {1000, 0, 1000})), 45, 1e-9);
}

TEST(Guidance, AGoodPlacementHasNoFinding) {
  PlacementObservation p{
      0, {gridView("cam1", 640, 512, 40, facing(10)), gridView("cam2", 640, 512, 40, facing(5))}};
  p.views[0].edge_sigma_px = 0.8;
  const auto a = assessPlacement(p, {}, {"cam1", "cam2"});
  EXPECT_TRUE(a.accept) << a.summary();
  EXPECT_EQ(a.summary(), "good");
  ASSERT_EQ(a.views.size(), 2u);
  EXPECT_NEAR(a.views[0].obliquity_deg, 10, 1e-9);
  EXPECT_EQ(a.views[0].points, 49);
}

TEST(Guidance, NotSeenNamesTheCameraAndTheDetectorsReason) {
  ViewObservation refused;
  refused.camera = "cam2";
  refused.detector_reason = "only 12 blobs";
  PlacementObservation p{3, {gridView("cam1", 640, 512), refused}};
  const auto a = assessPlacement(p, {}, {"cam1", "cam2", "cam3"});
  EXPECT_FALSE(a.accept);
  EXPECT_TRUE(has(a, FindingKind::NotSeen, "cam2"));
  EXPECT_TRUE(has(a, FindingKind::NotSeen, "cam3"));  // no view at all
  EXPECT_FALSE(has(a, FindingKind::NotSeen, "cam1"));
  EXPECT_NE(a.summary().find("target not seen by camera cam2 (only 12 blobs)"), std::string::npos)
      << a.summary();
}

TEST(Guidance, TooFewPointsTooObliqueAndBlurred) {
  ViewObservation v = gridView("cam1", 640, 512, 40, facing(70));
  v.ids.resize(10);
  v.points_px.resize(10);
  v.edge_sigma_px = 3.1;
  const auto a = assessPlacement({0, {v}}, {}, {"cam1"});
  EXPECT_TRUE(has(a, FindingKind::TooFewPoints, "cam1"));
  EXPECT_TRUE(has(a, FindingKind::TooOblique, "cam1"));
  EXPECT_TRUE(has(a, FindingKind::Blurred, "cam1"));
  EXPECT_NE(a.summary().find("too oblique for camera cam1"), std::string::npos);
  EXPECT_NE(a.summary().find("blurred in camera cam1"), std::string::npos);
  // Just inside the limits: nothing.
  ViewObservation ok = gridView("cam1", 640, 512, 40, facing(49));
  ok.edge_sigma_px = 1.4;
  EXPECT_TRUE(assessPlacement({0, {ok}}, {}, {"cam1"}).accept);
}

TEST(Guidance, TooCloseToAnEarlierPlacementByPose) {
  const PlacementObservation first{
      0, {gridView("cam1", 640, 512, 40, facing(0)), gridView("cam2", 640, 512, 40, facing(0))}};
  const PlacementObservation again{1,
                                   {gridView("cam1", 645, 512, 40, facing(2, 10)),
                                    gridView("cam2", 640, 515, 40, facing(1, 5))}};
  const auto a = assessPlacement(again, {first}, {"cam1", "cam2"});
  EXPECT_TRUE(has(a, FindingKind::TooClose)) << a.summary();
  EXPECT_EQ(a.closest_placement, 0);
  EXPECT_NEAR(a.closest_rotation_deg, 2, 1e-6);
  EXPECT_NE(a.summary().find("too close to placement 0"), std::string::npos);
  // Turned by 15 degrees in one camera: a new attitude, not too close.
  const PlacementObservation turned{
      2, {gridView("cam1", 645, 512, 40, facing(15)), gridView("cam2", 640, 515, 40, facing(1))}};
  EXPECT_FALSE(has(assessPlacement(turned, {first}, {"cam1", "cam2"}), FindingKind::TooClose));
}

TEST(Guidance, TooCloseWithoutPosesUsesTheImageShift) {
  const PlacementObservation first{0, {gridView("cam1", 640, 512)}};
  EXPECT_TRUE(has(assessPlacement({1, {gridView("cam1", 650, 505)}}, {first}, {"cam1"}),
                  FindingKind::TooClose));
  const auto moved = assessPlacement({1, {gridView("cam1", 800, 505)}}, {first}, {"cam1"});
  EXPECT_FALSE(has(moved, FindingKind::TooClose));
  EXPECT_NEAR(moved.closest_image_shift_px, std::hypot(160, 7), 1e-9);
}

TEST(Guidance, CoverageNamesEmptyCellsAndAMissingAttitudeSpread) {
  // Two placements, both in the left third of the image, the same attitude.
  const std::vector<PlacementObservation> acc{{0, {gridView("cam1", 200, 512, 25, facing(0))}},
                                              {1, {gridView("cam1", 210, 400, 25, facing(3, 50))}}};
  const auto c = assessCoverage(acc, {{"cam1", 1280, 1024}, {"cam2", 1280, 1024}});
  ASSERT_EQ(c.cameras.size(), 2u);
  const auto& c1 = c.cameras[0];
  EXPECT_EQ(c1.counts.size(), 9u);
  EXPECT_EQ(c1.counts[3] + c1.counts[0] + c1.counts[6], 98);  // the left column has them all
  EXPECT_NE(std::find(c1.empty_cells.begin(), c1.empty_cells.end(), "top right"),
            c1.empty_cells.end());
  EXPECT_TRUE(c1.attitude_from_pose);
  EXPECT_NEAR(c1.attitude_spread_deg, 3, 1e-6);
  EXPECT_FALSE(c.complete);
  bool attitude_hint = false, cam2_hint = false;
  for (const auto& h : c.hints) {
    attitude_hint |= h.find("attitudes so far differ by only 3°") != std::string::npos;
    cam2_hint |= h.find("camera cam2 has no accepted view") != std::string::npos;
  }
  EXPECT_TRUE(attitude_hint);
  EXPECT_TRUE(cam2_hint);

  // Spread over the image and turned: complete.
  std::vector<PlacementObservation> good;
  int k = 0;
  for (double v : {150.0, 512.0, 880.0})
    for (double u : {200.0, 640.0, 1080.0}) {
      good.push_back({k, {gridView("cam1", u, v, 20, facing(-20 + 5 * k))}});
      ++k;
    }
  const auto g = assessCoverage(good, {{"cam1", 1280, 1024}});
  EXPECT_TRUE(g.complete) << (g.hints.empty() ? "" : g.hints[0]);
  EXPECT_TRUE(g.cameras[0].empty_cells.empty());
}

// The turn about an axis: a pure roll is its angle, a tilt about a perpendicular axis adds
// nothing, and both together keep the roll (swing-twist).
TEST(Guidance, TwistIsTheTurnAboutTheAxisAlone) {
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  auto R = [](const Eigen::Vector3d& rv_deg) -> Eigen::Matrix3d {
    return makePose(rv_deg * kDegToRad, Eigen::Vector3d::Zero()).linear();
  };
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  EXPECT_NEAR(twistDeg(I, R({17, 0, 0}), x), 17, 1e-9);
  EXPECT_NEAR(twistDeg(I, R({-30, 0, 0}), x), -30, 1e-9);
  EXPECT_NEAR(twistDeg(I, R({0, 12, 0}), x), 0, 1e-9);
  // Roll 20° about the rod after a tilt of 8° about y: still 20° about the rod.
  EXPECT_NEAR(twistDeg(I, R({0, 8, 0}) * R({20, 0, 0}), x), 20, 1e-9);
  // Relative to a rolled first attitude, seen from a camera turned in any way.
  const Eigen::Matrix3d C = R({5, -40, 70});
  EXPECT_NEAR(twistDeg(C * R({10, 0, 0}), C * R({-15, 0, 0}), x), -25, 1e-9);
  EXPECT_NEAR(rollSpreadDeg({C, C * R({10, 0, 0}), C * R({-12, 0, 0}), C * R({4, 0, 0})}, x), 22,
              1e-9);
  EXPECT_EQ(rollSpreadDeg({C}, x), 0);
}

// While the intrinsics are refined, method R's guidance asks for the turn about the rod until
// the accepted placements span min_roll_spread_deg, naming the cameras and the turn to make;
// not when the rolls span it, nor when the intrinsics are held (no axis).
TEST(Guidance, AsksForTheRollAboutTheRodWhileTheIntrinsicsAreRefined) {
  auto rolled = [](double roll_deg, double tilt_deg) {
    return makePose({0, tilt_deg * kDegToRad, 0}, {0, 0, 1000}) *
           makePose({roll_deg * kDegToRad, 0, 0}, Eigen::Vector3d::Zero());
  };
  // Placements tilted 0..15° but rolled only 0, 3, 5°: spread about the rod 5°, well turned.
  std::vector<PlacementObservation> acc;
  const double rolls[] = {0, 3, 5}, tilts[] = {0, 8, 15};
  for (int k = 0; k < 3; ++k)
    acc.push_back({k,
                   {gridView("cam1", 300 + 300 * k, 512, 25, rolled(rolls[k], tilts[k])),
                    gridView("cam2", 300 + 300 * k, 512, 25, rolled(rolls[k], tilts[k]))}});
  const std::vector<CameraFrame> frames{{"cam1", 1280, 1024}, {"cam2", 1280, 1024}};
  GuidanceLimits L;
  L.grid = 1;  // coverage of the image is not what this test is about
  CoverageReport held = assessCoverage(acc, frames, L);
  assessRollSpread(acc, L, held);
  EXPECT_TRUE(held.complete) << (held.hints.empty() ? "" : held.hints[0]);
  EXPECT_TRUE(std::isnan(held.cameras[0].roll_spread_deg));

  L.roll_axis_target = Eigen::Vector3d::UnitX();
  CoverageReport c = assessCoverage(acc, frames, L);
  assessRollSpread(acc, L, c);
  EXPECT_NEAR(c.cameras[0].roll_spread_deg, 5, 1e-6);
  EXPECT_NEAR(c.cameras[1].roll_spread_deg, 5, 1e-6);
  EXPECT_FALSE(c.complete);
  ASSERT_EQ(c.hints.size(), 1u);
  EXPECT_EQ(c.hints[0],
            "cameras cam1, cam2: the intrinsics are being refined and the plate has turned about "
            "the rod by only 5° so far (want 30°); turn the plate about the rod by about ±15° on "
            "the next placements, one way and the other, so that the intrinsics can be told from "
            "the extrinsics");
  EXPECT_EQ(c.cameras[1].hints.back(), c.hints[0]);

  // Rolled −14° and +18°: 32°, no hint.
  acc.push_back({3,
                 {gridView("cam1", 400, 300, 25, rolled(-14, 2)),
                  gridView("cam2", 400, 300, 25, rolled(-14, 2))}});
  acc.push_back({4,
                 {gridView("cam1", 800, 700, 25, rolled(18, 4)),
                  gridView("cam2", 800, 700, 25, rolled(18, 4))}});
  CoverageReport ok = assessCoverage(acc, frames, L);
  assessRollSpread(acc, L, ok);
  EXPECT_NEAR(ok.cameras[0].roll_spread_deg, 32, 1e-6);
  EXPECT_TRUE(ok.complete) << (ok.hints.empty() ? "" : ok.hints[0]);
}

// Method L: while the intrinsics are refined, the bar's direction in the image must turn by
// min_bar_turn_spread_deg; the hint names the cameras, the turn and the tilt in depth.
TEST(Guidance, AsksForTheBarToTurnInTheImageWhileTheIntrinsicsAreRefined) {
  // A bar of 10 points through (u0, v0) at `deg` from the image's x axis.
  auto bar = [](const std::string& cam, double u0, double v0, double deg) {
    ViewObservation v;
    v.camera = cam;
    v.width = 1280;
    v.height = 1024;
    v.found = true;
    for (int i = 0; i < 10; ++i) {
      v.ids.push_back(i);
      v.points_px.push_back({u0 + (i - 4.5) * 40 * std::cos(deg * kDegToRad),
                             v0 + (i - 4.5) * 40 * std::sin(deg * kDegToRad)});
    }
    return v;
  };
  std::vector<PlacementObservation> acc{
      {0, {bar("cam1", 640, 500, 0), bar("cam2", 640, 500, 2)}},
      {1, {bar("cam1", 600, 520, 12), bar("cam2", 600, 520, 40)}}};
  const std::vector<CameraFrame> frames{{"cam1", 1280, 1024}, {"cam2", 1280, 1024}};
  GuidanceLimits L;  // method L counts a view from 6 points (defaultMinPointsPerView)
  L.min_points = 6;
  L.grid = 1;
  CoverageReport held = assessCoverage(acc, frames, L);
  assessBarTurnSpread(L, held);
  EXPECT_TRUE(held.complete) << (held.hints.empty() ? "" : held.hints[0]);

  L.bar_turn_rule = true;
  CoverageReport c = assessCoverage(acc, frames, L);
  assessBarTurnSpread(L, c);
  EXPECT_NEAR(c.cameras[0].attitude_spread_deg, 12, 1e-6);
  EXPECT_NEAR(c.cameras[1].attitude_spread_deg, 38, 1e-6);
  ASSERT_EQ(c.hints.size(), 1u);
  EXPECT_EQ(c.hints[0],
            "camera cam1: the intrinsics are being refined and the bar's direction in the image "
            "has turned by only 12° so far (want 35°); turn the bar in the image by about ±18° on "
            "the next placements, one way and the other, and tilt it in depth (one end up to 25° "
            "nearer the cameras than the other)");
  EXPECT_TRUE(c.cameras[1].hints.empty());
  // Turned the other way in cam1: 37°, no hint.
  acc.push_back({2, {bar("cam1", 700, 480, -25), bar("cam2", 700, 480, 10)}});
  CoverageReport ok = assessCoverage(acc, frames, L);
  assessBarTurnSpread(L, ok);
  EXPECT_TRUE(ok.complete) << (ok.hints.empty() ? "" : ok.hints[0]);
}

TEST(Guidance, AViewCountsFromTheLimitsMinimumOfPoints) {
  ViewObservation v = gridView("cam1", 640, 512);
  v.ids.resize(6);
  v.points_px.resize(6);
  EXPECT_FALSE(assessPlacement({0, {v}}, {}, {"cam1"}).accept);
  GuidanceLimits bar;  // method L's: calibrationMethod(Method::L).defaultMinPointsPerView()
  bar.min_points = 6;
  EXPECT_TRUE(assessPlacement({0, {v}}, {}, {"cam1"}, bar).accept);
  v.ids.resize(5);
  v.points_px.resize(5);
  EXPECT_FALSE(assessPlacement({0, {v}}, {}, {"cam1"}, bar).accept);
}

TEST(Guidance, CellNames) {
  EXPECT_EQ(cellName(0, 3), "top left");
  EXPECT_EQ(cellName(4, 3), "middle centre");
  EXPECT_EQ(cellName(8, 3), "bottom right");
  EXPECT_EQ(gridCell({-0.5, -0.5}, 1280, 1024, 3), 0);
  EXPECT_EQ(gridCell({1279.4, 1023.4}, 1280, 1024, 3), 8);
  EXPECT_EQ(gridCell({640, 512}, 1280, 1024, 3), 4);
}

cv::Mat renderedTarget(double blur_sigma_px, double noise = 1.0) {
  const CircleGridTarget target{CircleGridTargetConfig{}};
  CameraIntrinsics K;
  K.fx = K.fy = 800;
  K.cx = 319.5;
  K.cy = 239.5;
  K.width = 640;
  K.height = 480;
  RenderOptions o;
  o.supersample = 8;
  o.blur_sigma_px = blur_sigma_px;
  o.noise_sigma = noise;
  return render(K, makePose({0.2, -0.1, 0.05}, {0, 0, 1300}), sceneFromCircleGrid(target), o);
}

TEST(ImageFigures, SharpnessFollowsTheRenderedBlur) {
  double last = 0;
  for (const double sigma : {0.5, 1.0, 1.5, 2.5}) {
    const SharpnessFigure s = measureSharpness(renderedTarget(sigma));
    ASSERT_TRUE(s.measurable) << s.reason;
    EXPECT_GT(s.edge_sigma_px, last) << "blur " << sigma;
    // Within 0.25 px or 20 % of the blur it was rendered with (pixel integration adds ~0.3 px
    // in quadrature at the sharp end).
    EXPECT_NEAR(s.edge_sigma_px, sigma, std::max(0.25, 0.2 * sigma)) << "blur " << sigma;
    EXPECT_GT(s.contrast, 100);
    last = s.edge_sigma_px;
  }
}

TEST(ImageFigures, SharpnessOf16BitImagesAndUnmeasurableImages) {
  cv::Mat img8 = renderedTarget(1.0), img16;
  img8.convertTo(img16, CV_16U, 257);
  const SharpnessFigure a = measureSharpness(img8), b = measureSharpness(img16);
  ASSERT_TRUE(b.measurable);
  EXPECT_NEAR(a.edge_sigma_px, b.edge_sigma_px, 0.02);
  const SharpnessFigure flat = measureSharpness(cv::Mat(480, 640, CV_8U, cv::Scalar(90)));
  EXPECT_FALSE(flat.measurable);
  EXPECT_NE(flat.reason.find("too few edges"), std::string::npos);
  EXPECT_THROW(measureSharpness(cv::Mat(10, 10, CV_32F)), InputError);
}

TEST(ImageFigures, ExposureHints) {
  cv::Mat img = renderedTarget(1.0);
  EXPECT_EQ(measureExposure(img).hint, "ok");
  cv::Mat bright;
  img.convertTo(bright, CV_8U, 3.0, 30);
  const ExposureFigure b = measureExposure(bright);
  EXPECT_GT(b.saturated_fraction, 0.01);
  EXPECT_NE(b.hint.find("saturated"), std::string::npos);
  cv::Mat dark;
  img.convertTo(dark, CV_8U, 0.2);
  EXPECT_NE(measureExposure(dark).hint.find("underexposed"), std::string::npos);
  EXPECT_NEAR(measureExposure(cv::Mat(4, 4, CV_8U, cv::Scalar(51))).mean_fraction, 0.2, 1e-12);
}

}  // namespace
}  // namespace spancal::guidance
