// In-process fake cameras whose fill callback delivers each camera's rendered view of the
// circle-grid target (calib/render): the frame set must carry, per camera, exactly its view.
#include <gtest/gtest.h>

#include <cstring>

#include "acquire/fake_camera.hpp"
#include "acquire/rig.hpp"
#include "calib/render/render.hpp"
#include "calib/target/circle_grid_target.hpp"

namespace spancal::acquire {
namespace {

using namespace std::chrono_literals;
constexpr int kW = 320, kH = 240, kCams = 3;

TEST(RenderedViews, EachCameraDeliversItsOwnViewOfTheTarget) {
  const CircleGridTarget target{CircleGridTargetConfig{}};
  const PlanarScene scene = sceneFromCircleGrid(target);
  CameraIntrinsics K;
  K.fx = K.fy = 400;
  K.cx = (kW - 1) / 2.0;
  K.cy = (kH - 1) / 2.0;
  K.width = kW;
  K.height = kH;
  RenderOptions opt;
  opt.supersample = 4;

  std::vector<cv::Mat> views;
  views.reserve(kCams);  // the fill callbacks keep pointers into it
  std::vector<std::unique_ptr<fake::FakeCameraControl>> ctl;
  RigConfig cfg;
  std::vector<CameraOpener> openers;
  for (int i = 0; i < kCams; ++i) {
    const Pose T_cam_target =
        makePose({0.0, 0.15 * (i - 1), 0.05 * i}, {-180.0 + 40.0 * i, -180.0, 1400.0 + 100 * i});
    views.push_back(render(K, T_cam_target, scene, opt));
    ASSERT_EQ(views.back().type(), CV_8U);
    ctl.push_back(std::make_unique<fake::FakeCameraControl>());
    ctl.back()->camera = i;
    ctl.back()->width = kW;
    ctl.back()->height = kH;
    const cv::Mat* view = &views.back();
    ctl.back()->fill = [view](std::uint8_t* data, int w, int h, std::uint64_t) {
      for (int y = 0; y < h; ++y)
        std::memcpy(data + y * w, view->ptr<std::uint8_t>(y), std::size_t(w));
    };
    CameraConfig cc;
    cc.label = "view" + std::to_string(i);
    cc.roi = Roi{0, 0, kW, kH};
    cfg.cameras.push_back(cc);
    openers.push_back(fake::fake_opener("VIEW" + std::to_string(i), ctl.back().get()));
  }
  ASSERT_GT(cv::norm(views[0], views[1], cv::NORM_L1), 0) << "the views must differ";
  cfg.sets.window_ns = 250'000'000;
  cfg.sets.timeout_ns = 1'000'000'000;
  CameraRig rig(cfg, openers);
  rig.start();
  for (int k = 0; k < 5; ++k) {
    rig.trigger();
    auto s = rig.next_set(2s);
    ASSERT_TRUE(s && s->complete);
    for (int c = 0; c < kCams; ++c) {
      const Frame& f = s->frames[std::size_t(c)];
      const cv::Mat got(kH, kW, CV_8U, const_cast<std::byte*>(f.bytes().data()));
      EXPECT_EQ(cv::norm(got, views[std::size_t(c)], cv::NORM_INF), 0) << "camera " << c;
    }
  }
}

}  // namespace
}  // namespace spancal::acquire
