// Method R from rendered images to extrinsics, against the rig the images were rendered from.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "calib/core/error.hpp"
#include "calib/pipeline/rod_pipeline.hpp"
#include "calib/sim/rod_session.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

struct Errors {
  double rotation_arcsec = 0, translation_mm = 0;
};

Errors worstError(const RodSolution& sol, const RodTruth& truth) {
  Errors e;
  for (size_t k = 1; k < truth.T_base_cam.size(); ++k) {
    const PoseDifference d = poseDifference(truth.T_base_cam[k], sol.parameters.T_base_cam[k]);
    e.rotation_arcsec = std::max(e.rotation_arcsec, d.rotation_arcsec);
    e.translation_mm = std::max(e.translation_mm, d.translation_mm);
  }
  return e;
}

RodSimulation renderSession(const std::filesystem::path& dir, int cameras, int placements,
                            uint64_t seed) {
  RodSimOptions o;
  o.cameras = cameras;
  o.placements = placements;
  o.seed = seed;
  const RodSimulation sim = simulateRodRig(o);
  RenderOptions ro;
  ro.seed = seed;
  ro.blur_sigma_px = 0.8;
  ro.noise_sigma = 2.0;
  ro.supersample = 16;
  writeSimulatedRodSession(dir, sim, ro);
  return sim;
}

TEST(RodPipeline, PaperRigTwoCamerasFromRenderedImages) {
  testing::TempDir dir;
  const RodSimulation sim = renderSession(dir.path() / "s", 2, 3, 11);
  const RodPipelineResult r = solveRodSession(loadSession(dir.path() / "s"));
  ASSERT_EQ(r.detections.size(), 6u);
  for (const auto& d : r.detections) EXPECT_TRUE(d.detection.found) << d.detection.reason;
  const Errors joint = worstError(r.joint, sim.truth);
  const Errors closed = worstError(r.closed_form, sim.truth);
  // Over a 2.4 m baseline: a few hundredths of a millimetre is the appliance's promise.
  EXPECT_LT(joint.translation_mm, 0.05);
  EXPECT_LT(joint.rotation_arcsec, 3.0);
  EXPECT_LE(joint.translation_mm, closed.translation_mm * 1.5 + 0.005);
  // The joint fit minimises the image residual the closed form only approximates.
  EXPECT_LE(r.joint.extrinsics.sigma0_px, r.closed_form.extrinsics.cameras[1].rms_px + 1e-9);
  // Its predicted 1σ is honest: the error is within 4σ.
  const auto& c2 = r.joint.extrinsics.cameras[1];
  EXPECT_LT(joint.translation_mm, 4 * c2.sigma_translation_mm.norm());
  ASSERT_EQ(r.reverse.size(), 3u);
  EXPECT_LT(r.reverse[0].rms_deviation_mm, 0.05);
  EXPECT_EQ(r.leave_one_out.placements.size(), 3u);
  EXPECT_LT(r.leave_one_out.prediction_rms_px, 0.1);
}

TEST(RodPipeline, ThreeCamerasAlongALongerRod) {
  testing::TempDir dir;
  const RodSimulation sim = renderSession(dir.path() / "s", 3, 2, 5);
  RodPipelineOptions o;
  o.leave_one_out = false;
  const RodPipelineResult r = solveRodSession(loadSession(dir.path() / "s"), o);
  const Errors joint = worstError(r.joint, sim.truth);
  EXPECT_LT(joint.translation_mm, 0.1);  // camera 3 is 4.7 m from the base
  EXPECT_LT(joint.rotation_arcsec, 8.0);
  // Per camera, the error is within 4x the predicted 1-sigma.
  for (size_t k = 1; k < 3; ++k) {
    const auto& c = r.joint.extrinsics.cameras[k];
    const PoseDifference d = poseDifference(sim.truth.T_base_cam[k], c.T_base_cam);
    EXPECT_LT(d.translation_mm, 4 * c.sigma_translation_mm.norm()) << c.camera;
    EXPECT_LT(d.rotation_arcsec, 4 * c.sigma_rotation_arcsec.norm()) << c.camera;
  }
  const Errors closed = worstError(r.closed_form, sim.truth);
  EXPECT_LE(joint.translation_mm, closed.translation_mm * 1.5 + 0.005);
}

TEST(RodPipeline, ACameraThatNeverSeesTheTargetIsNamedWithTheReasons) {
  testing::TempDir dir;
  renderSession(dir.path() / "s", 2, 2, 3);
  for (const char* f : {"images/p000_cam2.png", "images/p001_cam2.png"})
    cv::imwrite((dir.path() / "s" / f).string(), cv::Mat(1026, 1282, CV_8U, cv::Scalar(60)));
  try {
    solveRodSession(loadSession(dir.path() / "s"));
    FAIL() << "expected SolveError";
  } catch (const SolveError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("camera 'cam2'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("p001_cam2.png"), std::string::npos) << msg;
  }
}

TEST(RodPipeline, ARefusedViewIsReportedAndTheRestStillSolves) {
  testing::TempDir dir;
  const RodSimulation sim = renderSession(dir.path() / "s", 2, 3, 8);
  cv::imwrite((dir.path() / "s/images/p001_cam2.png").string(),
              cv::Mat(1026, 1282, CV_8U, cv::Scalar(60)));
  RodPipelineOptions o;
  o.leave_one_out = false;
  const RodPipelineResult r = solveRodSession(loadSession(dir.path() / "s"), o);
  int refused = 0;
  for (const auto& d : r.detections) refused += !d.detection.found;
  EXPECT_EQ(refused, 1);
  EXPECT_EQ(r.input.views.size(), 5u);
  EXPECT_LT(worstError(r.joint, sim.truth).translation_mm, 0.08);
}

}  // namespace
}  // namespace spancal
