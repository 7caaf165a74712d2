#include <gtest/gtest.h>

#include <random>

#include "calib/core/error.hpp"
#include "calib/detect/circle_grid_detector.hpp"
#include "calib/geometry/disc_projection.hpp"
#include "calib/intrinsics/intrinsics_calibration.hpp"
#include "calib/render/render.hpp"
#include "calib/rod/rod_simulation.hpp"

namespace spancal {
namespace {

// The paper's camera 1 with some k2, so that the fit has a second radial term to find.
CameraIntrinsics truthCamera() {
  CameraIntrinsics c = paperIntrinsics(0);
  c.dist.k2 = 0.05;
  return c;
}

// Views of the target at 700-900 mm, tilted up to ~40°, observed as disc area centroids
// (what a blob detector measures) plus Gaussian noise.
std::vector<CircleObservations> simulateViews(const CircleGridTarget& target,
                                              const CameraIntrinsics& cam, int n, double noise_px,
                                              uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, noise_px);
  std::vector<CircleObservations> views;
  while (static_cast<int>(views.size()) < n) {
    const Eigen::Vector3d axis(u(rng), u(rng), 0.2 * u(rng));
    const double angle = (0.15 + 0.55 * std::abs(u(rng)));
    const Pose T = makePose(axis.normalized() * angle,
                            Eigen::Vector3d(60 * u(rng), 50 * u(rng), 800 + 100 * u(rng)));
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = T.rotation();
    const Eigen::Vector3d t = T.translation();
    const auto lin = cam.linearArray();
    const auto dist = cam.dist.asArray();
    CircleObservations obs;
    for (const auto& c : target.circles()) {
      double px[2];
      discImageCentroid(lin.data(), dist.data(), R.data(), t.data(), c.centre_target.x(),
                        c.centre_target.y(), c.diameter_mm, px);
      const Eigen::Vector2d p(px[0] + noise(rng), px[1] + noise(rng));
      if (cam.inImage(p, 40)) obs.push_back({c.id, p});
    }
    if (obs.size() >= 30) views.push_back(obs);
  }
  return views;
}

TEST(IntrinsicsCalibration, RecoversTheCameraAndBeatsTheCentreModel) {
  const CircleGridTarget target{CircleGridTargetConfig{}};
  const CameraIntrinsics truth = truthCamera();
  const auto views = simulateViews(target, truth, 12, 0.03, 5);
  const IntrinsicsCalibration r = calibrateIntrinsics(target, views, truth.width, truth.height);
  EXPECT_NEAR(r.intrinsics.fx, truth.fx, 1.0);
  EXPECT_NEAR(r.intrinsics.fy, truth.fy, 1.0);
  EXPECT_NEAR(r.intrinsics.cx, truth.cx, 1.0);
  EXPECT_NEAR(r.intrinsics.cy, truth.cy, 1.0);
  EXPECT_NEAR(r.intrinsics.dist.k1, truth.dist.k1, 0.003);
  EXPECT_NEAR(r.intrinsics.dist.p1, truth.dist.p1, 3e-4);
  // RMS of the residual vector (both axes): sqrt(2) x the per-axis noise, nothing more.
  EXPECT_NEAR(r.rms_px, 0.03 * std::sqrt(2.0), 0.006);
  ASSERT_EQ(r.views.size(), 12u);
  // The predicted 1σ covers the actual error of fx within a few σ.
  EXPECT_GT(r.sigma[0], 0);
  EXPECT_LT(std::abs(r.intrinsics.fx - truth.fx), 4 * r.sigma[0] + 1e-3);

  // The same data through the centre-point model (cv::calibrateCamera's) fits worse: the
  // perspective bias does not fit a pinhole model.
  IntrinsicsOptions centre;
  centre.centre_model = CentreModel::ProjectedCentre;
  const IntrinsicsCalibration rc =
      calibrateIntrinsics(target, views, truth.width, truth.height, centre);
  EXPECT_GT(rc.rms_px, 1.5 * r.rms_px);
}

TEST(IntrinsicsCalibration, RefusesTooFewViewsAndSparseViews) {
  const CircleGridTarget target{CircleGridTargetConfig{}};
  const auto views = simulateViews(target, truthCamera(), 9, 0.05, 1);
  EXPECT_THROW(calibrateIntrinsics(target, views, 1282, 1026), InputError);
  auto more = simulateViews(target, truthCamera(), 10, 0.05, 2);
  more[3].resize(5);
  try {
    calibrateIntrinsics(target, more, 1282, 1026);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("view 3"), std::string::npos) << e.what();
  }
}

TEST(IntrinsicsCalibration, FromRenderedImagesThroughOurDetector) {
  const CircleGridTarget target{CircleGridTargetConfig{}};
  const CameraIntrinsics truth = truthCamera();
  const PlanarScene scene = sceneFromCircleGrid(target);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<CircleObservations> views;
  for (int k = 0; views.size() < 10 && k < 40; ++k) {
    const Eigen::Vector3d axis(u(rng), u(rng), 0.2 * u(rng));
    const Pose T = makePose(axis.normalized() * (0.2 + 0.4 * std::abs(u(rng))),
                            Eigen::Vector3d(40 * u(rng), 30 * u(rng), 900 + 80 * u(rng)));
    RenderOptions ro;
    ro.seed = static_cast<uint64_t>(k) + 1;
    ro.noise_sigma = 2.0;
    ro.blur_sigma_px = 0.8;
    const CircleGridDetection d = detectCircleGrid(render(truth, T, scene, ro), target, {});
    if (!d.found() || d.circles.size() < 40) continue;
    CircleObservations obs;
    for (const auto& c : d.circles) obs.push_back({c.id, c.centre_px});
    views.push_back(obs);
  }
  ASSERT_EQ(views.size(), 10u);
  const IntrinsicsCalibration r = calibrateIntrinsics(target, views, truth.width, truth.height);
  EXPECT_NEAR(r.intrinsics.fx, truth.fx, 1.5);
  EXPECT_NEAR(r.intrinsics.cx, truth.cx, 1.5);
  EXPECT_NEAR(r.intrinsics.cy, truth.cy, 1.5);
  EXPECT_NEAR(r.intrinsics.dist.k1, truth.dist.k1, 0.005);
  EXPECT_LT(r.rms_px, 0.05);
  // Per-view errors are reported for every view.
  for (const auto& v : r.views) EXPECT_LT(v.rms_px, 0.08) << "view " << v.view;
}

}  // namespace
}  // namespace spancal
