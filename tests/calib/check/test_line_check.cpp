// The method-L rig check on synthetic observations (true area centroids of the bar's discs +
// noise at the detector's level): an unmoved rig holds, a camera moved 0.1 mm / 20″ is named,
// what one bar placement per pair leaves undetermined is said.
#include <gtest/gtest.h>

#include <random>

#include "calib/check/check_inputs.hpp"
#include "calib/check/line_check.hpp"
#include "calib/core/error.hpp"
#include "calib/core/residual_scale.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"

namespace spancal {
namespace {

constexpr double kNoisePx = 0.005;
constexpr int kCalibration = 20;  // placements, alternating cam1-cam2 and cam1-cam3

struct Rig {
  LineSimSession sim;
  ExtrinsicsSolution committed;
  LineSolveInput check;  // the placements after the calibration's
};

// The paper's rig with a third camera, calibrated on 20 placements; the check sees
// `per_pair` new placements in front of each pair.
Rig makeRig(uint64_t seed, int per_pair) {
  LineSimConfig c;
  c.cameras = paperRig(true);
  c.target.camera_ranges["cam3"] = {11, 20};
  c.placements = kCalibration + 2 * per_pair;
  c.evaluation_placements = 0;
  c.noise_px = kNoisePx;
  c.seed = seed;
  Rig r;
  r.sim = simulateLineSession(c);
  LineSolveInput calib = r.sim.input;
  calib.views.clear();
  r.check = r.sim.input;
  r.check.views.clear();
  for (const auto& v : r.sim.input.views)
    (v.placement < kCalibration ? calib : r.check).views.push_back(v);
  LineSolveOptions so;
  so.base_camera = "cam1";
  r.committed = solveLine(calib, so);
  setCameraResidualScales(r.committed);  // as the file carries it
  return r;
}

const CameraCheck& camera(const RigCheck& c, const std::string& name) {
  for (const auto& cc : c.cameras)
    if (cc.camera == name) return cc;
  throw std::runtime_error("no camera " + name);
}

// The committed file says the camera is where it was; the rig has it moved by dθ (rad, about
// base axes) and dt (mm): the same images as moving the camera.
ExtrinsicsSolution movedFile(ExtrinsicsSolution s, const std::string& cam,
                             const Eigen::Vector3d& dtheta, const Eigen::Vector3d& dt) {
  for (auto& c : s.cameras)
    if (c.camera == cam) {
      c.T_base_cam.linear() =
          Eigen::AngleAxisd(dtheta.norm(), dtheta.normalized()).toRotationMatrix().transpose() *
          c.T_base_cam.linear();
      c.T_base_cam.translation() -= dt;
    }
  return s;
}

TEST(LineCheck, CommittedFileCarriesTheBarsResidualScale) {
  const Rig r = makeRig(3, 1);
  EXPECT_EQ(r.committed.method, "L-bundle");
  double dof = 0;
  for (const auto& c : r.committed.cameras) {
    EXPECT_GT(c.residual_dof, 0) << c.camera;
    EXPECT_NEAR(c.residual_sigma_px, kNoisePx, 0.25 * kNoisePx) << c.camera;
    dof += c.residual_dof;
  }
  EXPECT_NEAR(dof, r.committed.dof, 1e-6);  // the shares add up to the solution's dof
}

TEST(LineCheck, UnmovedRigHolds) {
  for (uint64_t seed : {3u, 4u}) {
    for (int per_pair : {1, 3}) {
      const Rig r = makeRig(seed, per_pair);
      const RigCheck c = checkLineRig(r.check, r.committed);
      EXPECT_EQ(c.verdict, CheckVerdict::Holds) << c.summary;
      EXPECT_EQ(c.placements, 2 * per_pair);
      EXPECT_NE(c.summary.find("calibration holds"), std::string::npos) << c.summary;
      EXPECT_EQ(c.tests, 5);  // 2 change tests, 3 fit tests
      for (const auto& cc : c.cameras) {
        EXPECT_EQ(cc.verdict, CheckVerdict::Holds) << cc.message;
        EXPECT_TRUE(cc.fit_tested) << cc.camera;
        EXPECT_EQ(cc.fit_reference, "committed per-camera residual scale");
        EXPECT_LT(cc.fit_ratio, cc.fit_limit) << cc.message;
        if (cc.reference) continue;
        EXPECT_TRUE(cc.change_determined);
        // One placement per pair: a bar is a line, the rotation about it is not determined.
        EXPECT_EQ(cc.change_dof, per_pair == 1 ? 5 : 6) << cc.message;
        EXPECT_LT(cc.mahalanobis, cc.mahalanobis_limit) << cc.message;
        // The weight reproduces the distance (the benchmark judges moved files with it).
        EXPECT_NEAR(cc.change.dot(cc.change_weight * cc.change), std::pow(cc.mahalanobis, 2),
                    1e-6 * (1 + std::pow(cc.mahalanobis, 2)));
        EXPECT_LT(cc.fixed_rms_px, 3 * cc.free_rms_px) << cc.message;
      }
    }
  }
}

TEST(LineCheck, MovedCameraIsNamed) {
  for (int per_pair : {1, 3}) {
    const Rig r = makeRig(5, per_pair);
    // 20″ about a tilted axis and 0.1 mm across.
    const Eigen::Vector3d axis = Eigen::Vector3d(1, 1, 0).normalized();
    const ExtrinsicsSolution file =
        movedFile(r.committed, "cam3", axis * 20 / kRadToArcsec, {0.1, 0, 0});
    const RigCheck c = checkLineRig(r.check, file);
    EXPECT_EQ(c.verdict, CheckVerdict::Moved) << c.summary;
    const CameraCheck& cam3 = camera(c, "cam3");
    EXPECT_EQ(cam3.verdict, CheckVerdict::Moved) << cam3.message;
    EXPECT_GT(cam3.mahalanobis, cam3.mahalanobis_limit);
    EXPECT_NE(cam3.message.find("cam3 moved"), std::string::npos) << cam3.message;
    EXPECT_NE(cam3.message.find("recalibrate"), std::string::npos);
    EXPECT_NE(c.summary.find("cam3"), std::string::npos);
    EXPECT_EQ(camera(c, "cam2").verdict, CheckVerdict::Holds) << camera(c, "cam2").message;
    // The moved camera's residuals are absorbed by its change: the fit test does not fire, while
    // the committed extrinsics no longer predict the images.
    EXPECT_LT(cam3.fit_ratio, cam3.fit_limit);
    EXPECT_GT(cam3.fixed_rms_px, 3 * cam3.free_rms_px) << cam3.message;
    if (per_pair == 3) {  // fully determined: the change found is the movement
      EXPECT_NEAR(cam3.translation_mm, 0.1, 0.03) << cam3.message;
      EXPECT_NEAR(cam3.rotation_arcsec, 20, 6) << cam3.message;
    }
  }
}

TEST(LineCheck, NoisierImagesDoNotFit) {
  Rig r = makeRig(6, 1);
  LineSimConfig c;
  for (auto& v : r.check.views)
    if (v.camera == "cam2")
      for (auto& p : v.circles) p.centre_px += Eigen::Vector2d(0.01, -0.01) * ((p.id % 2) ? 1 : -1);
  const RigCheck k = checkLineRig(r.check, r.committed);
  EXPECT_EQ(camera(k, "cam2").verdict, CheckVerdict::DoesNotFit) << camera(k, "cam2").message;
  EXPECT_EQ(k.verdict, CheckVerdict::DoesNotFit);
}

TEST(LineCheck, CamerasItCannotJudgeSaySo) {
  Rig r = makeRig(7, 1);
  LineSolveInput check = r.check;
  std::erase_if(check.views, [](const TargetView& v) { return v.camera == "cam3"; });
  RigCheck c = checkLineRig(check, r.committed);
  EXPECT_EQ(c.verdict, CheckVerdict::CannotTell);
  EXPECT_NE(camera(c, "cam3").message.find("not seen"), std::string::npos);
  EXPECT_EQ(camera(c, "cam2").verdict, CheckVerdict::Holds);

  // The base camera not seen: every placement is seen by one camera only.
  check = r.check;
  std::erase_if(check.views, [](const TargetView& v) { return v.camera == "cam1"; });
  c = checkLineRig(check, r.committed);
  EXPECT_EQ(c.verdict, CheckVerdict::CannotTell);
  EXPECT_NE(c.summary.find("too few cameras"), std::string::npos) << c.summary;

  // Cameras that see the bar together but not with the base camera: the check cannot relate
  // them to the base, and says so for each (before issue 20's rebuild they entered the fit with
  // a free motion). cam3 is given cam2's views of the cam1-cam2 placements (never fitted).
  check = r.check;
  std::erase_if(check.views, [](const TargetView& v) { return v.camera != "cam2"; });
  for (size_t k = 0, n = check.views.size(); k < n; ++k) {
    TargetView v = check.views[k];
    v.camera = "cam3";
    check.views.push_back(v);
  }
  c = checkLineRig(check, r.committed);
  EXPECT_EQ(c.verdict, CheckVerdict::CannotTell) << c.summary;
  for (const char* name : {"cam2", "cam3"})
    EXPECT_NE(camera(c, name).reason.find("the base camera cam1 did not see the bar"),
              std::string::npos)
        << camera(c, name).message;

  // Too few points.
  check = r.check;
  for (auto& v : check.views)
    if (v.camera == "cam2") v.circles.resize(4);
  c = checkLineRig(check, r.committed);
  EXPECT_NE(camera(c, "cam2").reason.find("too few bar points"), std::string::npos);
}

// Issue 19: the rig's intrinsics files off by draws of a good separate calibration's 1σ (f ±1
// px of 5934, k1 ±0.005), stated, refined by the solve; two checks of one placement per pair.
TEST(LineCheck, RefinedCalibrationHoldsWithTheCommittedModels) {
  LineSimConfig c;
  c.cameras = paperRig(true);
  c.target.camera_ranges["cam3"] = {11, 20};
  c.placements = kCalibration + 4;
  c.evaluation_placements = 0;
  c.noise_px = kNoisePx;
  c.seed = 9;
  const LineSimSession sim = simulateLineSession(c);
  LineSolveInput calib = sim.input;
  calib.views.clear();
  for (const auto& v : sim.input.views)
    if (v.placement < kCalibration) calib.views.push_back(v);
  IntrinsicsCovariance C = IntrinsicsCovariance::Zero();
  C.diagonal() << 1, 1, 1, 1, 0, 0.005 * 0.005, 0, 0, 0, 0;
  std::mt19937_64 rng(99);
  std::normal_distribution<double> N;
  for (auto& cam : calib.cameras) {
    CameraIntrinsics& K = cam.intrinsics;
    for (double* v : {&K.fx, &K.fy, &K.cx, &K.cy}) *v += N(rng);
    K.dist.k1 += 0.005 * N(rng);
    calib.uncertainty.intrinsics[cam.name] = C;
  }
  LineSolveOptions so;
  so.base_camera = "cam1";
  ExtrinsicsSolution committed = solveLine(calib, so);
  setCameraResidualScales(committed);
  for (const auto& e : committed.cameras) {
    EXPECT_TRUE(e.intrinsics_refined) << e.camera;
    if (e.camera == "cam1") continue;
    ASSERT_TRUE(e.has_covariance_given_intrinsics) << e.camera;
    EXPECT_LT(e.covariance_given_intrinsics.trace(), e.covariance.trace()) << e.camera;
  }
  double d2_models = 0, d2_files = 0;
  for (int k = 0; k < 2; ++k) {
    LineSolveInput check = sim.input;
    check.cameras = calib.cameras;  // the rig's files
    check.views.clear();
    for (const auto& v : sim.input.views)
      if (v.placement == kCalibration + 2 * k || v.placement == kCalibration + 2 * k + 1)
        check.views.push_back(v);
    for (const auto& cc : checkLineRig(check, committed).cameras)
      d2_files += cc.mahalanobis * cc.mahalanobis;
    const CheckIntrinsics ci = checkIntrinsics(check.cameras, committed);
    EXPECT_EQ(ci.notes.size(), 3u);  // every file differs from its refined model
    check.cameras = ci.cameras;
    const RigCheck held = checkLineRig(check, committed);
    EXPECT_EQ(held.verdict, CheckVerdict::Holds) << held.summary;
    EXPECT_TRUE(held.notes.empty());
    for (const auto& cc : held.cameras) d2_models += cc.mahalanobis * cc.mahalanobis;
    // A camera moved 0.1 mm / 20″ is still named.
    const ExtrinsicsSolution file = movedFile(
        committed, "cam3", Eigen::Vector3d(1, 1, 0).normalized() * 20 / kRadToArcsec, {0.1, 0, 0});
    const RigCheck m = checkLineRig(check, file);
    EXPECT_EQ(camera(m, "cam3").verdict, CheckVerdict::Moved) << camera(m, "cam3").message;
    EXPECT_EQ(camera(m, "cam2").verdict, CheckVerdict::Holds) << camera(m, "cam2").message;
  }
  // 4 distances of χ²(5): mean 5, the sum's 1σ 6; the files held add the intrinsics' error.
  EXPECT_GT(d2_models, 2.0);
  EXPECT_LT(d2_models, 45.0);
  EXPECT_GT(d2_files, 3 * d2_models);
}

TEST(LineCheck, BadInputIsRefusedByName) {
  Rig r = makeRig(8, 1);
  LineSolveInput check = r.check;
  check.views.front().circles.front().centre_px.x() = std::nan("");
  EXPECT_THROW(checkLineRig(check, r.committed), InputError);
  ExtrinsicsSolution file = r.committed;
  file.cameras[1].covariance.setZero();
  file.cameras[1].covariance_given_intrinsics.setZero();
  try {
    checkLineRig(r.check, file);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cam2"), std::string::npos) << e.what();
  }
  file = r.committed;
  file.cameras.pop_back();
  EXPECT_THROW(checkLineRig(r.check, file), InputError);
}

}  // namespace
}  // namespace spancal
