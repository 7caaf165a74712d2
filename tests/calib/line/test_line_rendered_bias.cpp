// Method L's measurement model on rendered images of the paper's rig with the bar placed by
// hand (LineFreePlacement). Camera 2, turned 35° from camera 1, sees the bar obliquely along
// its length: the perspective bias of the discs' area centroids (what the detector measures)
// moves its image of the bar along the bar against camera 1's (~0.012 px either way, twice
// that for the 9 mm markers). The bar's pose absorbs only a common shift, so a projected-centre
// model turns camera 2 about the vertical instead (bench/line/study_line_rendered). Noise-free
// images: what is left is the bias and the detector's own systematic error.
#include <gtest/gtest.h>

#include "calib/line/line_detector.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"

namespace spancal {
namespace {

struct Session {
  LineSimSession sim;
  LineSolveInput detected;
};

const Session& rendered() {
  static const Session s = [] {
    LineSimConfig cfg;
    cfg.placements = 8;
    cfg.evaluation_placements = 0;
    cfg.free.enabled = true;
    cfg.render = true;
    // 16 bits: no quantisation, whose pattern acts on noise-free 8-bit images like noise.
    cfg.render_options = RenderOptions{16, 0.7, 0.0, 16, 1, 0, 0};
    cfg.clutter_discs = 0;
    cfg.seed = 3;
    Session out;
    out.sim = simulateLineSession(cfg);
    const BarTarget target(out.sim.input.target);
    // Grey moments: the smaller systematic error on noise-free images (blob.hpp), which would
    // otherwise act here like noise of ~0.004 px.
    LineDetectorOptions det;
    det.blobs.method = CentreMethod::GreyMoments;
    out.detected = out.sim.input;
    out.detected.views.clear();
    for (const auto& im : out.sim.images)
      for (const auto& c : out.sim.input.cameras)
        if (c.name == im.camera)
          out.detected.views.push_back(
              detectBar(im.image, target, c.intrinsics, im.camera, im.placement, det).view);
    return out;
  }();
  return s;
}

// Rotation error of camera 2 about each base axis, arcsec.
Eigen::Vector3d rotationError(const LineSimSession& sim, const ExtrinsicsSolution& s) {
  const Eigen::AngleAxisd aa(posesOf(s).at("cam2").rotation() *
                             sim.truth[1].T_base_cam.rotation().transpose());
  return aa.axis() * aa.angle() * kRadToArcsec;
}

TEST(LineRenderedBias, DefaultModelRemovesThePerspectiveBias) {
  const Session& s = rendered();
  ASSERT_EQ(s.detected.views.size(), 16u);
  LineSolveOptions point;
  point.bundle.disc_centroid_model = false;
  const ExtrinsicsSolution def = solveLine(s.detected), pt = solveLine(s.detected, point);
  const Eigen::Vector3d e_def = rotationError(s.sim, def), e_pt = rotationError(s.sim, pt);
  const auto d_def = poseDifference(s.sim.truth[1].T_base_cam, posesOf(def).at("cam2"));
  const auto d_pt = poseDifference(s.sim.truth[1].T_base_cam, posesOf(pt).at("cam2"));
  std::printf(
      "noise-free renders, 8 placements: default model %.2f\" %.4f mm (about y %+.2f\"), sigma0 "
      "%.4f px; projected-centre model %.2f\" %.4f mm (about y %+.2f\"), sigma0 %.4f px\n",
      d_def.rotation_arcsec, d_def.translation_mm, e_def.y(), def.sigma0_px, d_pt.rotation_arcsec,
      d_pt.translation_mm, e_pt.y(), pt.sigma0_px);
  // The bias is there and the projected-centre model shows it ...
  EXPECT_GT(std::abs(e_pt.y()), 4.0);
  // ... and the default model leaves a fraction of it.
  EXPECT_LT(std::abs(e_def.y()), 0.25 * std::abs(e_pt.y()));
  EXPECT_LT(d_def.rotation_arcsec, 0.3 * d_pt.rotation_arcsec);
  // The default model fits noise-free detections to the detector's systematic error.
  EXPECT_LT(def.sigma0_px, 0.5 * pt.sigma0_px);
}

// The residuals a report shows (lineViewResiduals, default model) are the adjustment's own.
TEST(LineRenderedBias, ViewResidualsFollowTheDefaultModel) {
  const Session& s = rendered();
  const LineSolveReport rep = solveLineDetailed(s.detected);
  const BarTarget target(s.detected.target);
  const auto T = posesOf(rep.adjusted);
  ASSERT_EQ(rep.adjusted.views.size(), s.detected.views.size());
  for (const auto& vr : rep.adjusted.views) {
    const TargetView* view = nullptr;
    for (const auto& v : s.detected.views)
      if (v.placement == vr.placement && v.camera == vr.camera) view = &v;
    const BarPlacement* pl = nullptr;
    for (const auto& p : rep.placements)
      if (p.placement == vr.placement) pl = &p;
    ASSERT_TRUE(view && pl);
    const CameraIntrinsics& K = s.detected.cameras[view->camera == "cam1" ? 0 : 1].intrinsics;
    double ss = 0;
    for (const auto& e : lineViewResiduals(target, K, T.at(view->camera), *pl, *view))
      ss += e.squaredNorm();
    EXPECT_NEAR(std::sqrt(ss / static_cast<double>(view->circles.size())), vr.rms_px, 1e-6);
  }
}

}  // namespace
}  // namespace spancal
