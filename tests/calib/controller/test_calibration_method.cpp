// The one face for both methods: the registry, detection refusals as values, the result the
// direct pipelines give, and the report built from that result.
#include <gtest/gtest.h>

#include <algorithm>

#include <opencv2/imgcodecs.hpp>

#include "calib/controller/calibration_method.hpp"
#include "calib/pipeline/rod_pipeline.hpp"
#include "calib/report/report_builder.hpp"
#include "calib/sim/line_session.hpp"
#include "calib/sim/rod_session.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

TEST(CalibrationMethod, RegistryGivesEachMethodItsOwnFace) {
  EXPECT_EQ(calibrationMethod(Method::R).method(), Method::R);
  EXPECT_EQ(calibrationMethod(Method::L).method(), Method::L);
  EXPECT_EQ(calibrationMethod(Method::R).targetName(), "the target");
  EXPECT_EQ(calibrationMethod(Method::L).targetName(), "the bar");
}

// Neither method throws for an image without its target, nor for one of the wrong size: the
// refusal is a value with the reason.
TEST(CalibrationMethod, DetectionRefusalIsAValueForBothMethods) {
  CameraIntrinsics in;
  in.fx = in.fy = 1000;
  in.cx = 320;
  in.cy = 240;
  in.width = 640;
  in.height = 480;
  const TargetSpec spec;
  for (const Method m : {Method::R, Method::L}) {
    const auto detector = calibrationMethod(m).detector(spec);
    const ViewDetection blank = detector->detect("cam1", in, cv::Mat::zeros(480, 640, CV_8UC1));
    EXPECT_FALSE(blank.found) << methodName(m);
    EXPECT_FALSE(blank.reason.empty()) << methodName(m);
    EXPECT_TRUE(blank.circles.empty());
    const ViewDetection wrong = detector->detect("cam1", in, cv::Mat::zeros(48, 64, CV_8UC1));
    EXPECT_FALSE(wrong.found);
    EXPECT_NE(wrong.reason.find("the intrinsics are for 640x480"), std::string::npos)
        << wrong.reason;
  }
}

TEST(CalibrationMethod, MethodRResultIsThePipelinesWithItsChecksAndItsReport) {
  testing::TempDir dir;
  RodSimOptions so;
  so.placements = 3;
  so.seed = 5;
  RenderOptions ro;
  ro.supersample = 8;
  ro.noise_sigma = 1.0;
  ro.blur_sigma_px = 0.8;
  writeSimulatedRodSession(dir.path() / "s", simulateRodRig(so), ro);
  const Session s = loadSession(dir.path() / "s");
  const ResultRecord r = calibrateSession(s).record;
  const RodPipelineResult direct = solveRodSession(s);
  EXPECT_EQ(r.method, Method::R);
  ASSERT_EQ(r.solution.cameras.size(), direct.joint.extrinsics.cameras.size());
  for (std::size_t k = 0; k < r.solution.cameras.size(); ++k)
    EXPECT_LT(poseDifference(r.solution.cameras[k].T_base_cam,
                             direct.joint.extrinsics.cameras[k].T_base_cam)
                  .translation_mm,
              1e-9);
  EXPECT_TRUE(r.leave_one_out.run);
  EXPECT_DOUBLE_EQ(r.leave_one_out.max_shift_mm, direct.leave_one_out.max_shift_mm);
  EXPECT_TRUE(r.model_fit.checked);
  EXPECT_EQ(r.model_fit.pass, direct.gate.pass) << r.model_fit.message;
  EXPECT_EQ(r.views.size(), direct.detections.size());
  // The stages: the closed form, then the joint adjustment (the solution itself), each camera's
  // fit and the final pose's change from it.
  ASSERT_EQ(r.stages.size(), 2u);
  EXPECT_EQ(r.stages[0].name, "closed form");
  EXPECT_EQ(r.stages[1].name, "joint adjustment");
  for (std::size_t k = 0; k < r.solution.cameras.size(); ++k) {
    const CameraExtrinsics& cf = direct.closed_form.extrinsics.cameras[k];
    ASSERT_EQ(r.stages[0].cameras[k].camera, cf.camera);
    EXPECT_DOUBLE_EQ(r.stages[0].cameras[k].rms_px, cf.rms_px);
    const PoseDifference d = poseDifference(cf.T_base_cam, r.solution.cameras[k].T_base_cam);
    EXPECT_NEAR(r.stages[0].cameras[k].translation_change_mm, d.translation_mm, 1e-9);
    EXPECT_NEAR(r.stages[0].cameras[k].rotation_change_arcsec, d.rotation_arcsec, 1e-6);
    EXPECT_DOUBLE_EQ(r.stages[1].cameras[k].rms_px, r.solution.cameras[k].rms_px);
    EXPECT_EQ(r.stages[1].cameras[k].translation_change_mm, 0);
  }
  // A non-base camera moved from the closed form: the stage says something.
  EXPECT_GT(r.stages[0].cameras[1].translation_change_mm, 0);
  // The method's check is the reverse calculation, as a table.
  EXPECT_EQ(r.method_check.rows.size(), direct.reverse.size());
  // The report from the result record carries the same solution and checks, with no second
  // solve.
  const report::CalibrationReport rep = report::buildReport(s, r);
  EXPECT_EQ(rep.method, 'R');
  EXPECT_NEAR(rep.loo_max_shift_mm, r.leave_one_out.max_shift_mm, 1e-12);
  EXPECT_EQ(rep.solution.cameras.size(), r.solution.cameras.size());
  // Without leave-one-out it says so.
  CalibrationOptions no_loo;
  no_loo.leave_one_out = false;
  EXPECT_FALSE(calibrateSession(s, no_loo).record.leave_one_out.run);
}

// Method L with three cameras in pairs: calib/line's leave-one-out runs (it leaves out only
// the placements it can) and the daemon needs no copy of its own.
TEST(CalibrationMethod, MethodLLeaveOneOutRunsWithCamerasInPairs) {
  testing::TempDir dir;
  LineSimConfig c;
  c.cameras = paperRig(true);
  c.target.camera_ranges["cam3"] = {11, 20};  // as cam2, mirrored (as the demo rig)
  c.placements = 8;
  c.seed = 7;
  c.render_options.supersample = 8;
  c.render_options.noise_sigma = 1.0;
  writeSimulatedLineSession(dir.path() / "s", c);
  const Session s = loadSession(dir.path() / "s");
  const ResultRecord r = calibrateSession(s).record;
  EXPECT_EQ(r.method, Method::L);
  EXPECT_TRUE(r.model_fit.checked);
  EXPECT_TRUE(r.model_fit.pass) << r.model_fit.message;
  EXPECT_TRUE(r.leave_one_out.run);
  EXPECT_GT(r.leave_one_out.max_shift_mm, 0);
  EXPECT_GT(r.leave_one_out.prediction_rms_px, 0);
  // The stages: the linear solution, then the bundle adjustment, every camera in each.
  ASSERT_EQ(r.stages.size(), 2u);
  EXPECT_EQ(r.stages[0].name, "linear solution");
  EXPECT_EQ(r.stages[1].name, "bundle adjustment");
  EXPECT_EQ(r.stages[0].cameras.size(), r.solution.cameras.size());
  double moved = 0;
  for (const auto& sc : r.stages[0].cameras) moved = std::max(moved, sc.translation_change_mm);
  EXPECT_GT(moved, 0) << "the adjustment moved no camera from the linear solution";
  const report::CalibrationReport rep = report::buildReport(s, r);
  EXPECT_EQ(rep.method, 'L');
  EXPECT_TRUE(rep.loo_run);
}

}  // namespace
}  // namespace spancal
