#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "calib/io/extrinsics_file.hpp"
#include "spancal_version.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

ExtrinsicsSolution sample() {
  ExtrinsicsSolution s;
  s.method = "R-joint";
  s.base_camera = "cam1";
  s.sigma0_px = 0.051;
  s.dof = 1200;
  CameraExtrinsics base;
  base.camera = "cam1";
  CameraExtrinsics other;
  other.camera = "cam2";
  other.T_base_cam =
      makePose(Eigen::Vector3d(0.01, -0.13, 0.07), Eigen::Vector3d(2447.85, 51.07, 43.65));
  other.sigma_rotation_arcsec = Eigen::Vector3d(1.5, 2.5, 0.7);
  other.sigma_translation_mm = Eigen::Vector3d(0.11, 0.05, 0.3);
  other.covariance.diagonal() << 1e-10, 2e-10, 3e-10, 0.01, 0.0025, 0.09;
  other.points = 245;
  other.rms_px = 0.049;
  s.cameras = {base, other};
  s.views.push_back({0, "cam2", 49, 0.05, 0.12});
  return s;
}

TEST(ExtrinsicsFile, YamlIsReadableByOpenCvFileStorage) {
  testing::TempDir dir;
  writeExtrinsics(dir.path(), sample(), {"sess-1", "2026-12-12T12:00:00Z", 3});
  cv::FileStorage fs((dir.path() / kExtrinsicsYaml).string(), cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  EXPECT_EQ(static_cast<std::string>(fs["base_camera"]), "cam1");
  EXPECT_EQ(static_cast<int>(fs["revision"]), 3);
  EXPECT_EQ(static_cast<std::string>(fs["written_by"]), std::string("spancal ") + kVersion);
  cv::FileNode cams = fs["cameras"];
  ASSERT_EQ(cams.size(), 2u);
  cv::Mat T;
  cams[1]["T_base_cam"] >> T;
  ASSERT_EQ(T.rows, 4);
  EXPECT_DOUBLE_EQ(T.at<double>(0, 3), 2447.85);
  EXPECT_EQ(static_cast<std::string>(cams[1]["name"]), "cam2");
}

TEST(ExtrinsicsFile, JsonRoundTripKeepsPosesAndSigmas) {
  testing::TempDir dir;
  const auto s = sample();
  writeExtrinsics(dir.path(), s, {"sess-1", "2026-12-12T12:00:00Z", 1});
  ExtrinsicsMetadata meta;
  const auto r = readExtrinsicsJson(dir.path() / kExtrinsicsJson, &meta);
  EXPECT_EQ(meta.session_id, "sess-1");
  EXPECT_EQ(meta.written_by, std::string("spancal ") + kVersion);
  ASSERT_EQ(r.cameras.size(), 2u);
  EXPECT_LT((r.cameras[1].T_base_cam.matrix() - s.cameras[1].T_base_cam.matrix()).norm(), 1e-9);
  EXPECT_DOUBLE_EQ(r.cameras[1].sigma_translation_mm.z(), 0.3);
}

}  // namespace
}  // namespace spancal
