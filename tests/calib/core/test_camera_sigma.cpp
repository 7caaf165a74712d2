// cameraSigma: a camera's one 1σ (docs/conventions.md), the 3-D norm of its per-axis 1σ.
#include <gtest/gtest.h>

#include <cmath>

#include "calib/core/extrinsics.hpp"
#include "calib/core/pose.hpp"

namespace spancal {
namespace {

TEST(CameraSigma, IsTheNormOfThePerAxisSigmaNotTheLargestAxis) {
  // Per axis 0.03, 0.04, 0.05 mm and 4″, 0″, 3″, with correlations (which the norm ignores).
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
  const Eigen::Vector3d r = Eigen::Vector3d(4, 0, 3) / kRadToArcsec, t(0.03, 0.04, 0.05);
  C.diagonal() << r.cwiseAbs2(), t.cwiseAbs2();
  C(3, 4) = C(4, 3) = 0.5 * t.x() * t.y();
  C(0, 5) = C(5, 0) = 0.3 * r.x() * t.z();
  const CameraSigma s = cameraSigma(C);
  EXPECT_NEAR(s.translation_mm, std::sqrt(0.03 * 0.03 + 0.04 * 0.04 + 0.05 * 0.05), 1e-15);
  EXPECT_NEAR(s.rotation_arcsec, 5.0, 1e-12);
  EXPECT_GT(s.translation_mm, t.maxCoeff() * 1.4);  // the largest axis would say 0.05
  // The camera's overload reads its covariance.
  CameraExtrinsics c;
  c.covariance = C;
  EXPECT_EQ(cameraSigma(c).translation_mm, s.translation_mm);
  EXPECT_EQ(cameraSigma(c).rotation_arcsec, s.rotation_arcsec);
}

TEST(CameraSigma, ZeroForTheBaseCameraAndForATraceRoundedBelowZero) {
  EXPECT_EQ(cameraSigma(CameraExtrinsics{}).translation_mm, 0);
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
  C(3, 3) = -1e-30;  // a held block after subtracting its share
  C(0, 0) = -1e-30;
  const CameraSigma s = cameraSigma(C);
  EXPECT_EQ(s.translation_mm, 0);
  EXPECT_EQ(s.rotation_arcsec, 0);
}

}  // namespace
}  // namespace spancal
