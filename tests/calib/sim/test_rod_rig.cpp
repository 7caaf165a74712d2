#include <gtest/gtest.h>

#include "calib/core/error.hpp"
#include "calib/sim/rod_rig.hpp"

namespace spancal {
namespace {

TEST(RodRig, WithoutJitterCameraTwoIsThePapersEquationNine) {
  RodRigOptions o;
  o.view_jitter_deg = 0;
  o.view_jitter_mm = 0;
  o.placements = 1;
  const RodRig rig = simulateRodRig(o);
  const Eigen::Vector3d t = rig.T_base_cam[1].translation();
  // Wu et al. 2018 eq. (9): t = (2447.85, 51.07, 43.65) mm. Their eqs. (7)-(9) are mutually
  // consistent to a few mm only (rounded, separately estimated), so allow that.
  EXPECT_NEAR(t.x(), 2447.85, 5.0);
  EXPECT_NEAR(t.y(), 51.07, 5.0);
  EXPECT_NEAR(t.z(), 43.65, 5.0);
  const Eigen::Matrix3d R_paper = (Eigen::Matrix3d() << 0.988641, -0.073643, -0.131015, 0.077397,
                                   0.996716, 0.023789, 0.128833, -0.033659, 0.991095)
                                      .finished();
  EXPECT_LT(rotationAngleArcsec(R_paper.transpose() * rig.T_base_cam[1].rotation()), 600.0);
}

TEST(RodRig, EveryCameraSeesItsTargetInEveryPlacement) {
  RodRigOptions o;
  o.cameras = 4;
  o.placements = 6;
  o.seed = 7;
  const RodRig rig = simulateRodRig(o);
  ASSERT_EQ(rig.T_base_rod.size(), 6u);
  const CircleGridTarget target(rig.target);
  for (int p = 0; p < 6; ++p) {
    for (int k = 0; k < 4; ++k) {
      const Pose T = rig.T_cam_target(k, p);
      const auto& cam = rig.intrinsics[static_cast<size_t>(k)];
      int inside = 0;
      for (const auto& c : target.circles()) {
        const Eigen::Vector3d pc = T * c.centre_target;
        inside += pc.z() > 600 && pc.z() < 1000 && cam.inImage(cam.project(pc));
      }
      EXPECT_GE(inside, 47) << "camera " << k << " placement " << p;
    }
  }
}

TEST(RodRig, PlacementsDifferAndSeedsReproduce) {
  RodRigOptions o;
  o.placements = 3;
  const RodRig a = simulateRodRig(o), b = simulateRodRig(o);
  EXPECT_TRUE(a.T_base_rod[2].isApprox(b.T_base_rod[2]));
  EXPECT_GT(poseDifference(a.T_base_rod[0], a.T_base_rod[1]).rotation_arcsec, 100.0);
  o.seed = 2;
  const RodRig c = simulateRodRig(o);
  EXPECT_FALSE(c.T_base_cam[1].isApprox(a.T_base_cam[1]));
}

TEST(RodRig, RefusesOneCamera) {
  RodRigOptions o;
  o.cameras = 1;
  EXPECT_THROW(simulateRodRig(o), InputError);
}

}  // namespace
}  // namespace spancal
