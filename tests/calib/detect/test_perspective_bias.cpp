// Perspective bias of circle centres (issue 2): the area centroid a detector measures is not
// the image of the circle's centre. Measured here on exactly rendered frames of method R's rig;
// calib/geometry/disc_projection.hpp's discImageCentroid (the model the pose refinement uses)
// predicts the centroid and removes the bias down to the detector's noise.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "calib/detect/circle_grid_detector.hpp"
#include "calib/geometry/disc_projection.hpp"
#include "calib/render/disc_image.hpp"
#include "calib/render/render.hpp"
#include "tests/calib/render/rig.hpp"

namespace spancal {
namespace {

struct Rms {
  double s2 = 0, max = 0;
  int n = 0;
  void add(double e) {
    s2 += e * e;
    max = std::max(max, e);
    ++n;
  }
  double rms() const { return std::sqrt(s2 / std::max(1, n)); }
};

TEST(PerspectiveBias, IsTenTimesTheDetectorErrorAndTheDiscModelRemovesIt) {
  const CameraIntrinsics cam = testrig::referenceCamera();
  const CircleGridTarget tg{CircleGridTargetConfig{}};
  const auto lin = cam.linearArray();
  const auto dist = cam.dist.asArray();
  Rms det, bias, bias_large, corrected;
  for (const auto& [z, tilt, axis] : {std::tuple{740.0, 0.7, 0.4}, std::tuple{800.0, 0.87, 2.0}}) {
    const Pose T = testrig::targetPose(z, tilt, axis, 0.3);
    RenderOptions o;
    o.bit_depth = 16;
    o.noise_sigma = 1.0 * 257;
    o.blur_sigma_px = 1.0;
    o.seed = 3;
    const cv::Mat img = render(cam, T, sceneFromCircleGrid(tg), o);
    CircleGridDetectorOptions opt;
    opt.camera = cam;
    const CircleGridDetection d = detectCircleGrid(img, tg, opt);
    ASSERT_TRUE(d.found()) << d.reason;
    ASSERT_GE(d.circles.size(), 45u);
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = T.linear();
    const Eigen::Vector3d t = T.translation();
    for (const auto& c : d.circles) {
      const auto& tc = tg.circle(c.id);
      const DiscImage gt = imageOfDisc(cam, T, {tc.centre_target, tc.diameter_mm});
      det.add((c.centre_px - gt.centroid_px).norm());
      const double b = (c.centre_px - gt.centre_projection_px).norm();
      bias.add(b);
      if (tc.kind == CircleKind::Large) bias_large.add(b);
      Eigen::Vector2d model;
      discImageCentroid(lin.data(), dist.data(), R.data(), t.data(), tc.centre_target.x(),
                        tc.centre_target.y(), tc.diameter_mm, model.data());
      corrected.add((c.centre_px - model).norm());
    }
  }
  std::cout << "detected - exact area centroid: RMS " << det.rms() << " px, max " << det.max
            << "\ndetected - projected centre (perspective bias): RMS " << bias.rms() << " px, max "
            << bias.max << " (Ø60: max " << bias_large.max << ")"
            << "\ndetected - discImageCentroid model: RMS " << corrected.rms() << " px, max "
            << corrected.max << "\n";
  RecordProperty("bias_rms_px", std::to_string(bias.rms()));
  RecordProperty("corrected_rms_px", std::to_string(corrected.rms()));
  EXPECT_LT(det.rms(), 0.015);
  EXPECT_GT(bias.rms(), 10 * det.rms());
  EXPECT_GT(bias_large.max, 0.5);
  // With the disc model the residual is the detector's own error.
  EXPECT_LT(corrected.rms(), 1.2 * det.rms() + 1e-3);
  EXPECT_LT(corrected.max, 0.05);
}

}  // namespace
}  // namespace spancal
