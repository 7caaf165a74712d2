// A session detected once (calib/pipeline/session_detection.hpp): one record per view, the
// solve from handed-over detections reads no image, and detections that are not the session's
// views are refused with the view named.
#include <gtest/gtest.h>

#include <filesystem>

#include "calib/controller/calibration_method.hpp"
#include "calib/core/error.hpp"
#include "calib/pipeline/rod_pipeline.hpp"
#include "calib/sim/rod_session.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

// Rendered once for the suite (a few seconds); a test that changes the folder copies it first.
const std::filesystem::path& renderedRodFolder() {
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
    ro.supersample = 4;  // enough for detection; the accuracy is not what is tested here
    writeSimulatedRodSession(dir.path() / "s", simulateRodRig(o), ro);
    return dir.path() / "s";
  }();
  return folder;
}

Session renderedRodSession(const std::filesystem::path& dir) {
  std::filesystem::copy(renderedRodFolder(), dir, std::filesystem::copy_options::recursive);
  return loadSession(dir);
}

SessionDetections detectedWith(const Session& s, int threads) {
  return detectSession(s, *calibrationMethod(Method::R).detector({s.grid, s.bar}),
                       sessionCameraModels(s), threads);
}

TEST(SessionDetection, OneRecordPerViewInSessionOrderOnAnyThreadCount) {
  testing::TempDir dir;
  const Session s = renderedRodSession(dir.path() / "s");
  const SessionDetections one = detectedWith(s, 1);
  const SessionDetections two = detectedWith(s, 2);
  std::size_t i = 0;
  for (const auto& p : s.placements)
    for (const auto& v : p.views) {
      ASSERT_LT(i, one.size());
      EXPECT_EQ(one[i].placement, p.index);
      EXPECT_EQ(one[i].camera, v.camera);
      EXPECT_EQ(one[i].group, v.group);
      EXPECT_EQ(one[i].image, v.image.string());
      EXPECT_TRUE(one[i].detection.found) << one[i].detection.reason;
      ASSERT_EQ(two[i].detection.circles.size(), one[i].detection.circles.size());
      for (std::size_t k = 0; k < one[i].detection.circles.size(); ++k)
        EXPECT_EQ(two[i].detection.circles[k].centre_px, one[i].detection.circles[k].centre_px);
      ++i;
    }
  EXPECT_EQ(one.size(), i);
}

TEST(SessionDetection, TheSolveFromHandedOverDetectionsReadsNoImage) {
  testing::TempDir dir;
  const Session s = renderedRodSession(dir.path() / "s");
  const CalibrationResult from_disk = calibrateSession(s);
  const SessionDetections detections = detectedWith(s, 0);
  // With the images gone, only the handed-over detections can give the same solution.
  std::filesystem::remove_all(s.dir / "images");
  EXPECT_THROW(calibrateSession(s), InputError);
  const CalibrationResult handed = calibrationMethod(Method::R).calibrate(s, detections, {});
  ASSERT_EQ(handed.record.solution.cameras.size(), from_disk.record.solution.cameras.size());
  for (std::size_t k = 0; k < handed.record.solution.cameras.size(); ++k)
    EXPECT_EQ(handed.record.solution.cameras[k].T_base_cam.matrix(),
              from_disk.record.solution.cameras[k].T_base_cam.matrix());
  // A view handed over as refused is left out, with its reason in the record.
  SessionDetections refused = detections;
  refused[1].detection = {false, "target not found: covered", {}, std::nullopt};
  const CalibrationResult less = calibrationMethod(Method::R).calibrate(s, refused, {});
  EXPECT_FALSE(less.record.views[1].found);
  EXPECT_EQ(less.record.views[1].reason, "target not found: covered");
  EXPECT_NE(less.record.solution.cameras[1].T_base_cam.matrix(),
            from_disk.record.solution.cameras[1].T_base_cam.matrix());
}

TEST(SessionDetection, DetectionsThatAreNotTheSessionsViewsAreRefusedNamingTheView) {
  testing::TempDir dir;
  const Session s = renderedRodSession(dir.path() / "s");
  const SessionDetections d = detectedWith(s, 0);
  EXPECT_NO_THROW(requireDetectionsOf(s, d));
  auto refusal = [&](const SessionDetections& bad) {
    try {
      requireDetectionsOf(s, bad);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  SessionDetections missing = d;
  missing.pop_back();
  EXPECT_NE(refusal(missing).find("no detection was handed over"), std::string::npos)
      << refusal(missing);
  SessionDetections extra = d;
  extra.push_back(d.front());
  EXPECT_NE(refusal(extra).find("1 detection(s) handed over for views the session does not list"),
            std::string::npos)
      << refusal(extra);
  SessionDetections swapped = d;
  std::swap(swapped[0], swapped[1]);
  const std::string why = refusal(swapped);
  EXPECT_NE(why.find("placement 1 camera '" + d[0].camera + "'"), std::string::npos) << why;
  SessionDetections renamed = d;
  renamed[2].image = "images/other.png";
  EXPECT_NE(refusal(renamed).find("images/other.png"), std::string::npos) << refusal(renamed);
  // And the solve checks them before it uses them.
  EXPECT_THROW(calibrationMethod(Method::R).calibrate(s, swapped, {}), InputError);
}

TEST(SessionDetection, AViewOfAnUnknownGroupOrACameraWithoutAModelIsNamed) {
  testing::TempDir dir;
  const Session s = renderedRodSession(dir.path() / "s");
  SessionDetections d = detectedWith(s, 0);
  d[0].group = "Z";
  try {
    (void)targetViewsOf(s, d);
    ADD_FAILURE() << "an unknown group was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown rod group 'Z'"), std::string::npos) << e.what();
  }
  CameraModels models = sessionCameraModels(s);
  models.erase(s.cameras.back().name);
  try {
    (void)detectSession(s, *calibrationMethod(Method::R).detector({s.grid, s.bar}), models, 1);
    ADD_FAILURE() << "a camera without a model was detected";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no camera model for camera '" + s.cameras.back().name),
              std::string::npos)
        << e.what();
  }
}

TEST(SessionDetection, CentreSigmaFigures) {
  const CircleObservations c = {{0, {0, 0}, 0.01}, {1, {0, 0}, 0.03}, {2, {0, 0}, 0.02}};
  EXPECT_DOUBLE_EQ(medianCentreSigmaPx(c), 0.02);
  EXPECT_DOUBLE_EQ(rmsCentreSigmaPx(c), std::sqrt((1e-4 + 9e-4 + 4e-4) / 3));
  EXPECT_EQ(medianCentreSigmaPx({}), 0);
  EXPECT_EQ(rmsCentreSigmaPx({}), 0);
}

}  // namespace
}  // namespace spancal
