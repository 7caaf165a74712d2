#include <gtest/gtest.h>

#include "calib/core/camera.hpp"
#include "calib/core/error.hpp"
#include "calib/rod/rod_simulation.hpp"

namespace spancal {
namespace {

// Wu et al. 2018 Table 1, camera 1.
CameraIntrinsics paperCamera() { return paperIntrinsics(0); }

TEST(Camera, ProjectsOpticalAxisToPrincipalPoint) {
  const auto c = paperCamera();
  const Eigen::Vector2d px = c.project(Eigen::Vector3d(0, 0, 800));
  EXPECT_NEAR(px.x(), c.cx, 1e-12);
  EXPECT_NEAR(px.y(), c.cy, 1e-12);
}

TEST(Camera, PixelToNormalisedInvertsProjectionOverTheWholeImage) {
  auto c = paperCamera();
  c.skew = 0.7;
  c.dist.k2 = 0.02;
  c.dist.p2 = -0.001;
  double worst = 0;
  for (int v = 0; v < c.height; v += 57) {
    for (int u = 0; u < c.width; u += 61) {
      const Eigen::Vector2d px(u, v);
      const Eigen::Vector2d xn = c.pixelToNormalised(px);
      worst = std::max(worst, (c.normalisedToPixel(xn) - px).norm());
    }
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(Camera, DistortionMovesCornersInwardForBarrel) {
  const auto c = paperCamera();  // k1 < 0: barrel
  const Eigen::Vector3d p(400, 300, 800);
  CameraIntrinsics ideal = c;
  ideal.dist = {};
  const Eigen::Vector2d d = c.project(p) - Eigen::Vector2d(c.cx, c.cy);
  const Eigen::Vector2d u = ideal.project(p) - Eigen::Vector2d(c.cx, c.cy);
  EXPECT_LT(d.norm(), u.norm());
}

TEST(Camera, ValidateNamesTheCameraAndTheProblem) {
  auto c = paperCamera();
  c.fx = -1;
  try {
    c.validate("camera 'cam2' (cam2.yaml)");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cam2.yaml"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("focal"), std::string::npos);
  }
}

}  // namespace
}  // namespace spancal
