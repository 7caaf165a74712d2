#include <gtest/gtest.h>

#include "calib/core/error.hpp"
#include "calib/io/intrinsics_file.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

CameraIntrinsics sample() {
  CameraIntrinsics c;
  c.fx = 5934.1;
  c.fy = 5933.8;
  c.cx = 701.2;
  c.cy = 512.9;
  c.skew = 0.31;
  c.dist = {-0.21, 0.35, 0.001, -0.0007, 0.02};
  c.width = 1392;
  c.height = 1040;
  return c;
}

TEST(IntrinsicsFile, RoundTripIsExact) {
  testing::TempDir dir;
  const auto c = sample();
  saveIntrinsics(dir.path() / "cam.yaml", c);
  const auto r = loadIntrinsics(dir.path() / "cam.yaml");
  EXPECT_EQ(r.fx, c.fx);
  EXPECT_EQ(r.skew, c.skew);
  EXPECT_EQ(r.dist.k3, c.dist.k3);
  EXPECT_EQ(r.dist.p2, c.dist.p2);
  EXPECT_EQ(r.width, c.width);
}

TEST(IntrinsicsFile, AcceptsFourCoefficientsAndOpenCvLayout) {
  testing::TempDir dir;
  const auto f = dir.write("cam.yaml", R"(%YAML:1.0
---
image_width: 1282
image_height: 1026
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1601.6, 0., 622.9, 0., 1601.9, 541.8, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 4
   cols: 1
   dt: d
   data: [ -0.07, 0., 0.008, 0. ]
)");
  const auto c = loadIntrinsics(f);
  EXPECT_DOUBLE_EQ(c.dist.k1, -0.07);
  EXPECT_DOUBLE_EQ(c.dist.p1, 0.008);
  EXPECT_EQ(c.dist.k3, 0.0);
}

TEST(IntrinsicsFile, ErrorsNameTheFileAndTheKey) {
  testing::TempDir dir;
  const auto missing_key = dir.write("a.yaml", "%YAML:1.0\n---\nimage_width: 10\n");
  try {
    loadIntrinsics(missing_key);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("a.yaml"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("camera_matrix"), std::string::npos) << e.what();
  }
  const auto garbage = dir.write("b.yaml", "%YAML:1.0\n---\ncamera_matrix: [1, 2\n  : : :\n");
  EXPECT_THROW(loadIntrinsics(garbage), InputError);
  EXPECT_THROW(loadIntrinsics(dir.path() / "none.yaml"), InputError);
}

}  // namespace
}  // namespace spancal
