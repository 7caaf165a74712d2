// The rig check on synthetic observations (true area centroids + noise): an unmoved rig holds,
// a moved camera is named, cameras the check cannot judge say so.
#include <gtest/gtest.h>

#include "calib/check/rig_check.hpp"
#include "calib/core/error.hpp"
#include "calib/core/residual_scale.hpp"
#include "calib/rod/rod_simulation.hpp"

#include <Eigen/Cholesky>

namespace spancal {
namespace {

constexpr double kNoisePx = 0.005;

struct Rig {
  RodSimulation sim;
  ExtrinsicsSolution committed;
  RodInput check;  // the placements after the calibration's
};

// A 3-camera rig calibrated on 5 placements; the check sees `check_placements` new ones.
Rig makeRig(uint64_t seed, int check_placements) {
  RodSimOptions o;
  o.cameras = 3;
  o.placements = 5 + check_placements;
  o.seed = seed;
  Rig r;
  r.sim = simulateRodRig(o);
  simulateRodObservations(r.sim.input, r.sim.truth, CentreModel::AreaCentroid, kNoisePx,
                          seed * 31 + 7);
  RodInput calib = r.sim.input;
  calib.views.clear();
  r.check = r.sim.input;
  r.check.views.clear();
  for (const auto& v : r.sim.input.views) (v.placement < 5 ? calib : r.check).views.push_back(v);
  r.committed = solveRodJoint(calib).extrinsics;
  return r;
}

std::vector<double> sigmas(const RodInput& in) {
  return std::vector<double>(in.views.size(), kNoisePx);
}

const CameraCheck& camera(const RigCheck& c, const std::string& name) {
  for (const auto& cc : c.cameras)
    if (cc.camera == name) return cc;
  throw std::runtime_error("no camera " + name);
}

// Moves camera k of the committed file by a rotation (rad) about base x and a translation (mm).
void moveCommitted(ExtrinsicsSolution& s, size_t k, double rot_rad, const Eigen::Vector3d& t_mm) {
  Pose& T = s.cameras[k].T_base_cam;
  T.linear() = Eigen::AngleAxisd(rot_rad, Eigen::Vector3d::UnitX()).toRotationMatrix() * T.linear();
  T.translation() += t_mm;
}

TEST(RigCheck, UnmovedRigHolds) {
  for (uint64_t seed : {3u, 4u}) {
    for (int placements : {1, 3}) {
      const Rig r = makeRig(seed, placements);
      const RigCheck c = checkRodRig(r.check, sigmas(r.check), r.committed);
      EXPECT_EQ(c.verdict, CheckVerdict::Holds) << c.summary;
      EXPECT_EQ(c.placements, placements);
      EXPECT_NE(c.summary.find("calibration holds"), std::string::npos) << c.summary;
      for (const auto& cc : c.cameras) {
        EXPECT_EQ(cc.verdict, CheckVerdict::Holds) << cc.message;
        if (cc.reference) continue;
        EXPECT_TRUE(cc.change_determined);
        EXPECT_LT(cc.mahalanobis, cc.mahalanobis_limit) << cc.message;
        // The committed extrinsics predict the images nearly as well as the free fit.
        EXPECT_LT(cc.fixed_rms_px, 5 * cc.free_rms_px) << cc.message;
      }
    }
  }
}

TEST(RigCheck, MovedCameraIsNamed) {
  Rig r = makeRig(5, 1);
  ExtrinsicsSolution moved = r.committed;
  // The committed file says cam3 is where it was; the rig now has it 0.1 mm / 20″ away.
  moveCommitted(moved, 2, 20.0 / kRadToArcsec, {0.1, 0, 0});
  const RigCheck c = checkRodRig(r.check, sigmas(r.check), moved);
  EXPECT_EQ(c.verdict, CheckVerdict::Moved);
  const CameraCheck& cam3 = camera(c, r.sim.input.cameras[2].name);
  EXPECT_EQ(cam3.verdict, CheckVerdict::Moved);
  // The change found is the movement, within its own 1σ: check − file = −Δ.
  const Pose& was = r.committed.cameras[2].T_base_cam;
  const Pose& file = moved.cameras[2].T_base_cam;
  Eigen::Matrix<double, 6, 1> expected;
  expected << Eigen::AngleAxisd(was.rotation() * file.rotation().transpose()).angle() *
                  Eigen::AngleAxisd(was.rotation() * file.rotation().transpose()).axis(),
      was.translation() - file.translation();
  const Eigen::Matrix<double, 6, 1> off = cam3.change - expected;
  EXPECT_LT(off.dot(cam3.change_covariance.ldlt().solve(off)), 22.5)  // χ²₆ 99.9 %
      << cam3.message;
  EXPECT_GT(cam3.mahalanobis, cam3.mahalanobis_limit);
  EXPECT_NE(cam3.message.find(cam3.camera + " moved"), std::string::npos) << cam3.message;
  EXPECT_NE(cam3.message.find("recalibrate"), std::string::npos);
  EXPECT_NE(c.summary.find(cam3.camera), std::string::npos);
  EXPECT_EQ(camera(c, r.sim.input.cameras[1].name).verdict, CheckVerdict::Holds);
}

TEST(RigCheck, CameraNotSeenCannotBeTold) {
  Rig r = makeRig(6, 1);
  const std::string cam2 = r.sim.input.cameras[1].name;
  RodInput check = r.check;
  std::erase_if(check.views, [&](const TargetView& v) { return v.camera == cam2; });
  const RigCheck c = checkRodRig(check, sigmas(check), r.committed);
  EXPECT_EQ(c.verdict, CheckVerdict::CannotTell);
  EXPECT_EQ(camera(c, cam2).verdict, CheckVerdict::CannotTell);
  EXPECT_NE(camera(c, cam2).message.find("cannot tell"), std::string::npos);
  EXPECT_EQ(camera(c, r.sim.input.cameras[2].name).verdict, CheckVerdict::Holds);
}

TEST(RigCheck, BaseCameraNotSeenCannotTellAnything) {
  Rig r = makeRig(7, 1);
  RodInput check = r.check;
  const std::string base = r.sim.input.cameras[0].name;
  std::erase_if(check.views, [&](const TargetView& v) { return v.camera == base; });
  const RigCheck c = checkRodRig(check, sigmas(check), r.committed);
  EXPECT_EQ(c.verdict, CheckVerdict::CannotTell);
  EXPECT_NE(c.summary.find("too few cameras"), std::string::npos) << c.summary;
  for (const auto& cc : c.cameras) EXPECT_EQ(cc.verdict, CheckVerdict::CannotTell);
}

TEST(RigCheck, FewCirclesCannotBeTold) {
  Rig r = makeRig(8, 1);
  const std::string cam3 = r.sim.input.cameras[2].name;
  for (auto& v : r.check.views)
    if (v.camera == cam3) v.circles.resize(6);
  const RigCheck c = checkRodRig(r.check, sigmas(r.check), r.committed);
  EXPECT_EQ(camera(c, cam3).verdict, CheckVerdict::CannotTell);
  EXPECT_NE(camera(c, cam3).reason.find("too few circles"), std::string::npos);
}

TEST(RigCheck, ImagesThatNoLongerFitTheIntrinsicsAreFlagged) {
  Rig r = makeRig(9, 1);
  // cam2 was refocused: its images now follow a different principal point and focal length,
  // while the check (and the committed calibration) still use the old intrinsics.
  RodSimulation changed = r.sim;
  auto& K = changed.input.cameras[1].intrinsics;
  K.fx *= 1.01;
  K.fy *= 1.01;
  K.dist.k1 += 0.02;
  simulateRodObservations(changed.input, changed.truth, CentreModel::AreaCentroid, kNoisePx, 99);
  const std::string cam2 = r.sim.input.cameras[1].name;
  for (auto& v : r.check.views)
    if (v.camera == cam2)
      for (const auto& w : changed.input.views)
        if (w.camera == cam2 && w.placement == v.placement) v.circles = w.circles;
  const RigCheck c = checkRodRig(r.check, sigmas(r.check), r.committed);
  const CameraCheck& cc = camera(c, cam2);
  EXPECT_NE(cc.verdict, CheckVerdict::Holds) << cc.message;
  EXPECT_NE(c.verdict, CheckVerdict::Holds);
}

TEST(RigCheck, NoisierImagesThanTheCalibrationAreFlagged) {
  // cam3's check images scatter 1.6× more than in the calibration (a smeared lens, vibration):
  // its residual scale against its own committed scale is far beyond F(ν, ν_ref)'s limit.
  Rig r = makeRig(12, 1);
  setCameraResidualScales(r.committed);
  const std::string cam3 = r.sim.input.cameras[2].name;
  RodInput noisy = r.sim.input;
  simulateRodObservations(noisy, r.sim.truth, CentreModel::AreaCentroid, 1.6 * kNoisePx, 77);
  for (auto& v : r.check.views)
    if (v.camera == cam3)
      for (const auto& w : noisy.views)
        if (w.camera == cam3 && w.placement == v.placement) v.circles = w.circles;
  const RigCheck c = checkRodRig(r.check, sigmas(r.check), r.committed);
  const CameraCheck& cc = camera(c, cam3);
  EXPECT_EQ(cc.verdict, CheckVerdict::DoesNotFit) << cc.message;
  EXPECT_TRUE(cc.fit_tested);
  EXPECT_NEAR(std::sqrt(cc.fit_ratio), 1.6, 0.25) << cc.message;
  EXPECT_NE(cc.message.find("does not fit"), std::string::npos) << cc.message;
  EXPECT_EQ(cc.fit_reference, "committed per-camera residual scale");
  EXPECT_EQ(camera(c, r.sim.input.cameras[1].name).verdict, CheckVerdict::Holds);
  EXPECT_EQ(c.verdict, CheckVerdict::DoesNotFit);
}

TEST(RigCheck, FitReferenceFallsBackExplicitlyForOlderFiles) {
  const Rig r = makeRig(13, 1);
  // The solver's solution has per-view residuals but not the per-camera field (the writer adds
  // it): rebuilt from the views, and said so.
  RigCheck c = checkRodRig(r.check, sigmas(r.check), r.committed);
  EXPECT_NE(camera(c, r.sim.input.cameras[1].name).fit_reference.find("rebuilt"),
            std::string::npos);
  EXPECT_EQ(c.tests, 5);
  // No views either: the pooled σ0.
  ExtrinsicsSolution pooled = r.committed;
  pooled.views.clear();
  c = checkRodRig(r.check, sigmas(r.check), pooled);
  const CameraCheck& p = camera(c, r.sim.input.cameras[1].name);
  EXPECT_NE(p.fit_reference.find("pooled"), std::string::npos);
  EXPECT_DOUBLE_EQ(p.fit_reference_sigma_px, r.committed.sigma0_px);
  EXPECT_EQ(c.tests, 5);
  // Nothing at all: no fit test, the change tests alone share the false-alarm rate.
  pooled.sigma0_px = 0;
  pooled.dof = 0;
  c = checkRodRig(r.check, sigmas(r.check), pooled);
  EXPECT_FALSE(camera(c, r.sim.input.cameras[1].name).fit_tested);
  EXPECT_NE(camera(c, r.sim.input.cameras[1].name).fit_reference.find("not tested"),
            std::string::npos);
  EXPECT_EQ(c.tests, 2);
  EXPECT_EQ(c.verdict, CheckVerdict::Holds) << c.summary;
}

TEST(RigCheck, RefusesInputItCannotJudge) {
  Rig r = makeRig(10, 1);
  EXPECT_THROW(checkRodRig(r.check, {}, r.committed), InputError);
  ExtrinsicsSolution other = r.committed;
  other.cameras.pop_back();
  EXPECT_THROW(checkRodRig(r.check, sigmas(r.check), other), InputError);
  ExtrinsicsSolution rebased = r.committed;
  rebased.base_camera = r.sim.input.cameras[1].name;
  RodInput check = r.check;
  check.base_camera = r.sim.input.cameras[0].name;
  EXPECT_THROW(checkRodRig(check, sigmas(check), rebased), InputError);
  RigCheckOptions bad;
  bad.false_alarm_rate = 0;
  EXPECT_THROW(checkRodRig(r.check, sigmas(r.check), r.committed, bad), InputError);
  std::vector<double> nan_sigma = sigmas(r.check);
  nan_sigma[0] = std::nan("");
  EXPECT_THROW(checkRodRig(r.check, nan_sigma, r.committed), InputError);
  ExtrinsicsSolution no_cov = r.committed;
  for (auto& c : no_cov.cameras)  // a file without covariance (nor the one given the intrinsics)
    c.covariance.setZero(), c.has_covariance_given_intrinsics = false;
  RigCheck dummy;
  EXPECT_THROW(dummy = checkRodRig(r.check, sigmas(r.check), no_cov), InputError);
}

}  // namespace
}  // namespace spancal
