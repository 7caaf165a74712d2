// Free views (issue 24) detected once with the placements' views (detectSession), checked when
// handed over (requireDetectionsOf), and handed to method R's problem (RodInput::free_views).
// A camera with free views has its intrinsics estimated by the joint adjustment; what reaches
// the committed camera models is that estimate (issue 24 item 3).
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>

#include "calib/controller/calibration_method.hpp"
#include "calib/core/error.hpp"
#include "calib/io/camera_model_file.hpp"
#include "calib/pipeline/line_pipeline.hpp"
#include "calib/pipeline/result_records.hpp"
#include "calib/pipeline/rod_pipeline.hpp"
#include "calib/sim/rod_session.hpp"
#include "support/free_view_images.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

#define EXPECT_HAS(msg, part) EXPECT_NE((msg).find(part), std::string::npos) << (msg)

// A rendered 2-camera, 3-placement session with 3 free views of cam2, then 2 of cam1, then one
// blank image of cam1 (the target not in it): rendered once, copied per test.
const std::filesystem::path& renderedFolder() {
  static const testing::TempDir dir;
  static const std::filesystem::path folder = [] {
    RodSimOptions o;
    o.cameras = 2;
    o.placements = 3;
    o.seed = 5;
    RenderOptions ro;
    ro.seed = 5;
    ro.blur_sigma_px = 0.8;
    ro.noise_sigma = 2.0;
    ro.supersample = 4;
    Session s = writeSimulatedRodSession(dir.path() / "s", simulateRodRig(o), ro);
    testing::addRenderedFreeViews(s, s.cameras[1].name, 3, ro);
    testing::addRenderedFreeViews(s, s.cameras[0].name, 2, ro);
    const auto& K = s.cameras[0].intrinsics;
    cv::imwrite((s.dir / "images/blank.png").string(),
                cv::Mat(K.height, K.width, CV_8U, cv::Scalar(30)));
    s.free_views.push_back({s.cameras[0].name, "images/blank.png"});
    saveSession(s);
    return s.dir;
  }();
  return folder;
}

Session rendered(const std::filesystem::path& dir) {
  std::filesystem::copy(renderedFolder(), dir, std::filesystem::copy_options::recursive);
  return loadSession(dir);
}

SessionDetections detected(const Session& s) {
  return detectSession(s, *makeGridViewDetector(s.grid), sessionCameraModels(s), 2);
}

TEST(SessionFreeViewDetection, DetectedOnceAfterThePlacementsViewsInSessionOrder) {
  testing::TempDir dir;
  const Session s = rendered(dir.path() / "s");
  ASSERT_EQ(s.free_views.size(), 6u);
  const SessionDetections d = detected(s);
  std::size_t placement_views = 0;
  for (const auto& p : s.placements) placement_views += p.views.size();
  ASSERT_EQ(d.size(), placement_views + 6);
  for (std::size_t i = 0; i < placement_views; ++i) EXPECT_FALSE(d[i].isFreeView());
  for (std::size_t k = 0; k < 6; ++k) {
    const DetectedView& v = d[placement_views + k];
    EXPECT_EQ(v.free_view, static_cast<int>(k));
    EXPECT_EQ(v.placement, -1);
    EXPECT_EQ(v.camera, s.free_views[k].camera);
    EXPECT_EQ(v.image, s.free_views[k].image.string());
    EXPECT_TRUE(v.group.empty());
    EXPECT_EQ(v.where(), "free view " + std::to_string(k + 1));
    if (k < 5) {
      EXPECT_TRUE(v.detection.found) << v.where() << ": " << v.detection.reason;
    }
  }
  EXPECT_FALSE(d.back().detection.found);
  EXPECT_FALSE(d.back().detection.reason.empty());
  // The placements' views alone make the problem's views; the found free views its free views.
  EXPECT_EQ(targetViewsOf(s, d).size(), placement_views);
  const std::vector<FreeView> free = freeViewsOf(d);
  ASSERT_EQ(free.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_EQ(free[k].index, static_cast<int>(k));
    EXPECT_EQ(free[k].camera, s.free_views[k].camera);
    EXPECT_EQ(free[k].circles.size(), d[placement_views + k].detection.circles.size());
  }
}

TEST(SessionFreeViewDetection, HandedOverDetectionsMustHoldTheFreeViewsTooNamingThem) {
  testing::TempDir dir;
  const Session s = rendered(dir.path() / "s");
  const SessionDetections d = detected(s);
  EXPECT_NO_THROW(requireDetectionsOf(s, d));
  const auto refusal = [&](const SessionDetections& bad) {
    try {
      requireDetectionsOf(s, bad);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  SessionDetections missing = d;
  missing.pop_back();
  EXPECT_HAS(refusal(missing), "free view 6 camera '" + s.free_views[5].camera +
                                   "' (images/blank.png): no detection was handed over");
  SessionDetections swapped = d;
  std::swap(swapped[swapped.size() - 2], swapped[swapped.size() - 3]);
  EXPECT_HAS(refusal(swapped), "free view 4 camera '" + s.free_views[3].camera + "' (" +
                                   s.free_views[3].image.string() +
                                   "): the detection handed over is of free view 5");
  SessionDetections as_placement = d;
  as_placement.back().free_view = -1;
  as_placement.back().placement = 0;
  EXPECT_HAS(refusal(as_placement), "the detection handed over is of placement 1");
  SessionDetections without_free(d.begin(), d.end() - 6);
  EXPECT_HAS(refusal(without_free), "free view 1");
}

TEST(SessionFreeViewDetection, TheRodProblemReceivesThemAndTheSessionSolvesAndRecordsThem) {
  testing::TempDir dir;
  Session s = rendered(dir.path() / "s");
  // cam1 has only 2 free views found: without a 1σ for its intrinsics that is too few to
  // calibrate them from (refused, naming it); with one stated they are refined about the given.
  try {
    (void)solveRodSession(s, RodPipelineOptions{});
    ADD_FAILURE() << "2 free views without a stated 1σ were taken";
  } catch (const InputError& e) {
    EXPECT_HAS(std::string(e.what()), "camera " + s.cameras[0].name + ": 2 free views");
  }
  s.tolerances.intrinsics_sigma = {0.3, 0.3, 0.3, 0.3, 0, 0.001, 0, 0.0002, 0.0002, 0};
  RodPipelineOptions o;
  o.leave_one_out = false;
  const RodPipelineResult r = solveRodSession(s, o);
  ASSERT_EQ(r.input.free_views.size(), 5u);
  EXPECT_EQ(r.input.free_views[0].camera, s.cameras[1].name);
  EXPECT_EQ(r.input.free_views[4].index, 4);
  EXPECT_TRUE(r.gate.pass) << r.gate.message();
  const ResultRecord rec = rodResultRecord(s, r, false, o.solver.centre_model);
  ASSERT_EQ(rec.inputs.size(), 2u);
  EXPECT_EQ(rec.inputs[0].free_views, 2);  // cam1: two found, the blank one refused
  EXPECT_EQ(rec.inputs[1].free_views, 3);
  ASSERT_EQ(rec.free_views.size(), 6u);
  EXPECT_FALSE(rec.free_views[5].found);
  EXPECT_EQ(rec.free_views[5].image, "images/blank.png");
  EXPECT_FALSE(rec.free_views[5].reason.empty());
  EXPECT_GT(rec.free_views[0].circles, 0);
  std::size_t placement_views = 0;
  for (const auto& p : s.placements) placement_views += p.views.size();
  EXPECT_EQ(rec.views.size(), placement_views);
  EXPECT_FALSE(rec.session_inputs.contains("free_views"));
  // What the session estimated is what the committed camera models carry: the record's camera
  // and its OpenCV file hold the refined intrinsics, flagged refined.
  for (std::size_t k = 0; k < 2; ++k) {
    const CameraExtrinsics& c = rec.solution.cameras[k];
    EXPECT_TRUE(c.intrinsics_refined) << c.camera;
    EXPECT_EQ(c.intrinsics.fx, r.joint.refined.intrinsics[k].fx) << c.camera;
    EXPECT_EQ(c.intrinsics.cx, r.joint.refined.intrinsics[k].cx) << c.camera;
    EXPECT_NE(c.intrinsics.fx, s.cameras[k].intrinsics.fx) << c.camera;
    cv::FileStorage fs(cameraOpencvYaml(c, {}), cv::FileStorage::READ | cv::FileStorage::MEMORY);
    cv::Mat K;
    fs["camera_matrix"] >> K;
    ASSERT_FALSE(K.empty()) << c.camera;
    EXPECT_NEAR(K.at<double>(0, 0), r.joint.refined.intrinsics[k].fx, 1e-9) << c.camera;
    EXPECT_NEAR(K.at<double>(0, 2), r.joint.refined.intrinsics[k].cx, 1e-9) << c.camera;
  }
  // Through the record's file and back: the counts survive.
  const ResultRecord back = resultRecordFromJson(resultRecordToJson(rec), "solution.json");
  EXPECT_EQ(back.inputs[1].free_views, 3);
  ASSERT_EQ(back.free_views.size(), 6u);
  EXPECT_EQ(back.free_views[5].reason, rec.free_views[5].reason);
  // And the service's way: handed-over detections give the same problem.
  const CalibrationResult handed = calibrationMethod(Method::R).calibrate(s, detected(s), {});
  EXPECT_EQ(handed.record.solution.cameras[1].intrinsics.fx, rec.solution.cameras[1].intrinsics.fx);
  EXPECT_EQ(handed.record.inputs[1].free_views, 3);
}

TEST(SessionFreeViewDetection, ASessionOfFreeViewsOnlyOrMethodLWithFreeViewsIsNotSolved) {
  testing::TempDir dir;
  Session s = rendered(dir.path() / "s");
  s.placements.clear();
  try {
    (void)solveRodSession(s, RodPipelineOptions{});
    ADD_FAILURE() << "a session of free views only was solved";
  } catch (const InputError& e) {
    EXPECT_HAS(std::string(e.what()), "no placements, only 6 free view(s)");
  }
  Session l = s;
  l.method = Method::L;
  l.placements.push_back({0, {{"cam1", "", "images/p000_cam1.png"}}});
  try {
    (void)solveLineSession(l, SessionDetections{}, LinePipelineOptions{});
    ADD_FAILURE() << "method L took free views";
  } catch (const InputError& e) {
    EXPECT_HAS(std::string(e.what()), "6 free view(s): method L does not take free views yet");
  }
}

}  // namespace
}  // namespace spancal
