// The bar detector (line_detector.hpp) on rendered images of the paper's rig with clutter,
// and method L end to end from rendered images (a few placements, to keep the test short).
#include <gtest/gtest.h>

#include "calib/core/error.hpp"
#include "calib/line/line_detector.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"

namespace spancal {
namespace {

struct Rendered {
  LineSimSession sim;
  BarTarget target{paperBarConfig()};
};

const Rendered& rendered() {
  static const Rendered r = [] {
    LineSimConfig cfg;
    cfg.placements = 6;
    cfg.evaluation_placements = 0;
    cfg.render = true;
    cfg.seed = 5;
    cfg.noise_px = 0;
    cfg.centre = SimCentreModel::AreaCentroid;
    Rendered out;
    out.sim = simulateLineSession(cfg);
    return out;
  }();
  return r;
}

const CameraIntrinsics& intrinsicsOf(const LineSimSession& s, const std::string& cam) {
  for (const auto& c : s.input.cameras)
    if (c.name == cam) return c.intrinsics;
  throw InputError("no camera " + cam);
}

TEST(LineDetector, FindsTheConfiguredRangeWithSubPixelCentres) {
  const auto& r = rendered();
  ASSERT_EQ(r.sim.images.size(), 12u);
  double ss = 0;
  int n = 0;
  for (const auto& im : r.sim.images) {
    const LineDetection d =
        detectBar(im.image, r.target, intrinsicsOf(r.sim, im.camera), im.camera, im.placement);
    // The simulated observation (noise 0, exact area centroid) of the same view.
    const TargetView* truth = nullptr;
    for (const auto& v : r.sim.input.views)
      if (v.placement == im.placement && v.camera == im.camera) truth = &v;
    ASSERT_NE(truth, nullptr);
    ASSERT_EQ(d.view.circles.size(), truth->circles.size()) << im.camera << " " << im.placement;
    for (size_t k = 0; k < truth->circles.size(); ++k) {
      EXPECT_EQ(d.view.circles[k].id, truth->circles[k].id);
      ss += (d.view.circles[k].centre_px - truth->circles[k].centre_px).squaredNorm();
      ++n;
    }
    EXPECT_GT(d.blobs, d.line_blobs);  // the clutter was seen and rejected
  }
  const double rms = std::sqrt(ss / n);
  std::printf("detector vs exact area centroid: %.4f px RMS over %d points\n", rms, n);
  EXPECT_LT(rms, 0.05);
}

TEST(LineDetector, RefusesAnImageWithoutBarOrWithAmbiguousIndexing) {
  const auto& r = rendered();
  const auto& im = r.sim.images.front();
  const cv::Mat blank(im.image.size(), im.image.type(), cv::Scalar(20));
  EXPECT_THROW(detectBar(blank, r.target, intrinsicsOf(r.sim, im.camera), im.camera, 0),
               SolveError);
  // Without markers and without a range, any offset along the bar fits: refused.
  BarTargetConfig cfg = paperBarConfig();
  cfg.marker_ids.clear();
  cfg.camera_ranges.clear();
  try {
    detectBar(im.image, BarTarget(cfg), intrinsicsOf(r.sim, im.camera), im.camera, 0);
    FAIL() << "ambiguous indexing accepted";
  } catch (const SolveError& e) {
    EXPECT_NE(std::string(e.what()).find("indexings"), std::string::npos) << e.what();
  }
  // A marker configured at point 11 where the image (which shows points 1-16 of this
  // placement) has an ordinary circle: no consistent indexing.
  ASSERT_GE(detectBar(im.image, r.target, intrinsicsOf(r.sim, im.camera), im.camera, 0).line_blobs,
            11);
  cfg = paperBarConfig();
  cfg.marker_ids = {0, 10};
  try {
    detectBar(im.image, BarTarget(cfg), intrinsicsOf(r.sim, im.camera), im.camera, 0);
    FAIL() << "inconsistent indexing accepted";
  } catch (const SolveError& e) {
    EXPECT_NE(std::string(e.what()).find("no consistent indexing"), std::string::npos) << e.what();
  }
}

TEST(LineSolver, FromRenderedImagesOfThePaperRig) {
  const auto& r = rendered();
  LineSolveInput in = r.sim.input;
  in.views.clear();
  for (const auto& im : r.sim.images)
    in.views.push_back(
        detectBar(im.image, r.target, intrinsicsOf(r.sim, im.camera), im.camera, im.placement)
            .view);
  const LineSolveReport rep = solveLineDetailed(in);
  const auto T = posesOf(rep.adjusted);
  const auto e = poseDifference(r.sim.truth[1].T_base_cam, T.at("cam2"));
  const auto el = poseDifference(r.sim.truth[1].T_base_cam, posesOf(rep.linear).at("cam2"));
  std::printf(
      "rendered, 6 placements: linear %.1f\" %.3f mm, adjusted %.1f\" %.3f mm, sigma0 %.4f px\n",
      el.rotation_arcsec, el.translation_mm, e.rotation_arcsec, e.translation_mm,
      rep.adjusted.sigma0_px);
  EXPECT_LT(e.translation_mm, 0.5);
  EXPECT_LT(e.rotation_arcsec, 60);
  EXPECT_LT(e.translation_mm, el.translation_mm);
}

}  // namespace
}  // namespace spancal

namespace spancal {
namespace {

TEST(LineSolver, FromRenderedImagesOfThreeCameras) {
  LineSimConfig cfg;
  cfg.cameras = paperRig(true);
  cfg.target.camera_ranges["cam3"] = {11, 20};
  cfg.placements = 8;  // 4 per pair
  cfg.evaluation_placements = 0;
  cfg.render = true;
  cfg.seed = 9;
  const LineSimSession sim = simulateLineSession(cfg);
  const BarTarget target(sim.input.target);
  LineSolveInput in = sim.input;
  in.views.clear();
  for (const auto& im : sim.images)
    in.views.push_back(
        detectBar(im.image, target, intrinsicsOf(sim, im.camera), im.camera, im.placement).view);
  const LineSolveReport rep = solveLineDetailed(in);
  const auto T = posesOf(rep.adjusted), Tl = posesOf(rep.linear);
  for (size_t c = 1; c < 3; ++c) {
    const auto& name = sim.truth[c].name;
    const auto e = poseDifference(sim.truth[c].T_base_cam, T.at(name));
    const auto el = poseDifference(sim.truth[c].T_base_cam, Tl.at(name));
    std::printf("rendered 3 cameras, %s: linear %.1f\" %.3f mm, adjusted %.1f\" %.3f mm\n",
                name.c_str(), el.rotation_arcsec, el.translation_mm, e.rotation_arcsec,
                e.translation_mm);
    EXPECT_LT(e.translation_mm, 0.5);
    EXPECT_LT(e.rotation_arcsec, 60);
    EXPECT_LT(e.translation_mm, el.translation_mm);
  }
}

}  // namespace
}  // namespace spancal
