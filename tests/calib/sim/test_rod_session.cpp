#include <gtest/gtest.h>

#include "calib/core/error.hpp"
#include "calib/io/session.hpp"
#include "calib/sim/rod_session.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

TEST(RodSession, WritesALoadableSessionWithImagesAndTruth) {
  testing::TempDir dir;
  RodSimOptions o;
  o.placements = 2;
  const RodSimulation rig = simulateRodRig(o);
  RenderOptions ro;
  ro.noise_sigma = 1.0;
  ro.blur_sigma_px = 0.7;
  writeSimulatedRodSession(dir.path() / "s", rig, ro);
  const Session s = loadSession(dir.path() / "s");
  ASSERT_EQ(s.placements.size(), 2u);
  ASSERT_EQ(s.placements[1].views.size(), 2u);
  const cv::Mat img = loadViewImage(s, s.placements[1].views[1]);
  EXPECT_EQ(img.cols, 1282);
  double lo = 0, hi = 0;
  cv::minMaxLoc(img, &lo, &hi);
  EXPECT_GT(hi - lo, 150);  // the target is in the picture, not a blank frame
  const GroundTruth t = readGroundTruth(dir.path() / "s" / kGroundTruthFile);
  ASSERT_EQ(t.T_base_cam.size(), 2u);
  EXPECT_TRUE(t.T_base_cam[1].isApprox(rig.truth.T_base_cam[1], 1e-12));
  EXPECT_TRUE(t.T_base_rod[1].isApprox(rig.truth.T_base_rod.at(1), 1e-12));
}

TEST(RodSession, RefusesANonEmptyDirectory) {
  testing::TempDir dir;
  dir.write("s/x.txt", "occupied");
  EXPECT_THROW(writeSimulatedRodSession(dir.path() / "s", simulateRodRig(RodSimOptions{}), {}),
               InputError);
}

}  // namespace
}  // namespace spancal
