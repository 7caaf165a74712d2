#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>

#include "calib/core/error.hpp"
#include "calib/io/atomic_file.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "calib/io/intrinsics_file.hpp"
#include "calib/io/json_file.hpp"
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

TEST(ExtrinsicsFile, WritesEachCamerasResidualScaleAndReadsItBack) {
  testing::TempDir dir;
  ExtrinsicsSolution s = sample();
  // Two placements: cam1 and cam2 in both, 49 and 51 points.
  s.views = {{0, "cam1", 49, 0.004, 0.01},
             {0, "cam2", 51, 0.006, 0.02},
             {1, "cam1", 49, 0.005, 0.01},
             {1, "cam2", 51, 0.007, 0.02}};
  writeExtrinsics(dir.path(), s, {"sess-1", "2026-12-12T12:00:00Z", 1});
  const auto r = readExtrinsicsJson(dir.path() / kExtrinsicsJson);
  ASSERT_EQ(r.cameras.size(), 2u);
  // cam2: 2·102 observations − its pose (6) − its share of two rod poses (6·51/100 each).
  const double dof2 = 2 * 102 - 6 - 2 * 6 * 51.0 / 100;
  const double ssr2 = 0.006 * 0.006 * 51 + 0.007 * 0.007 * 51;
  EXPECT_NEAR(r.cameras[1].residual_dof, dof2, 1e-9);
  EXPECT_NEAR(r.cameras[1].residual_sigma_px, std::sqrt(ssr2 / dof2), 1e-12);
  EXPECT_NEAR(r.cameras[0].residual_dof, 2 * 98 - 2 * 6 * 49.0 / 100, 1e-9);
  // The shares add up to the solution's dof (observations − poses).
  EXPECT_NEAR(r.cameras[0].residual_dof + r.cameras[1].residual_dof, 2 * 200 - 6 - 12, 1e-9);
  EXPECT_EQ(r.dof, 1200);
  ASSERT_EQ(r.views.size(), 4u);
  EXPECT_DOUBLE_EQ(r.views[3].rms_px, 0.007);
  // A file written before the field: no residual scale, nothing invented.
  nlohmann::json j = readJsonFile(dir.path() / kExtrinsicsJson);
  for (auto& c : j["cameras"]) {
    c.erase("residual_sigma_px");
    c.erase("residual_dof");
  }
  writeFileAtomically(dir.path() / "old.json", j.dump(), 0644);
  const auto old = readExtrinsicsJson(dir.path() / "old.json");
  EXPECT_EQ(old.cameras[1].residual_dof, 0);
  EXPECT_EQ(old.cameras[1].residual_sigma_px, 0);
  // A broken field is refused, naming it.
  j["cameras"][1]["residual_sigma_px"] = -1;
  j["cameras"][1]["residual_dof"] = 10;
  writeFileAtomically(dir.path() / "bad.json", j.dump(), 0644);
  try {
    readExtrinsicsJson(dir.path() / "bad.json");
    ADD_FAILURE() << "a negative residual scale was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("residual_sigma_px"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace spancal

namespace spancal {
namespace {

TEST(ExtrinsicsFile, RefinedIntrinsicsAndErrorBudgetAreWrittenAndTheIntrinsicsExported) {
  ExtrinsicsSolution s = sample();
  CameraExtrinsics& c = s.cameras[1];
  c.intrinsics_refined = true;
  c.intrinsics.fx = 1601.2, c.intrinsics.fy = 1600.9, c.intrinsics.cx = 641.3;
  c.intrinsics.cy = 512.8, c.intrinsics.dist.k1 = -0.0701;
  c.intrinsics.width = 1282, c.intrinsics.height = 1026;
  c.intrinsics_shift_sigma[0] = 0.8, c.intrinsics_shift_sigma[5] = -1.5;
  c.intrinsics_covariance.diagonal() << 0.04, 0.04, 0.05, 0.05, 0, 4e-7, 0, 1e-8, 1e-8, 0;
  c.has_budget = true;
  c.budget = {"cam2", 1.1, 0.008, 6.0, 0.05, 0.1, 0.02, 0.2, 0.001, 6.2, 0.054};
  const nlohmann::json j = extrinsicsToJson(s, {"sess-1", "2026-12-12T12:00:00Z", 3});
  const auto& jc = j["cameras"][1];
  EXPECT_DOUBLE_EQ(jc["refined_intrinsics"]["values"]["fx"].get<double>(), 1601.2);
  EXPECT_DOUBLE_EQ(jc["refined_intrinsics"]["shift_sigma"]["k1"].get<double>(), -1.5);
  EXPECT_DOUBLE_EQ(jc["error_budget"]["intrinsics"]["translation_mm"].get<double>(), 0.05);
  EXPECT_DOUBLE_EQ(jc["error_budget"]["total"]["rotation_arcsec"].get<double>(), 6.2);
  EXPECT_FALSE(j["cameras"][0].contains("refined_intrinsics"));  // the base camera: not refined

  testing::TempDir dir;
  const auto files = writeRefinedIntrinsics(dir.path(), s);
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(files[0].filename(), "intrinsics_refined_cam2.yaml");
  // In the format `spancal intrinsics` writes: it can be given back as a camera's intrinsics.
  const CameraIntrinsics back = loadIntrinsics(files[0]);
  EXPECT_DOUBLE_EQ(back.fx, 1601.2);
  EXPECT_DOUBLE_EQ(back.dist.k1, -0.0701);
  EXPECT_EQ(back.width, 1282);
  const auto cov = loadIntrinsicsCovariance(files[0]);
  ASSERT_TRUE(cov.has_value());
  EXPECT_DOUBLE_EQ((*cov)(2, 2), 0.05);
  EXPECT_EQ(refinedIntrinsicsFileName("cam 2/x"), "intrinsics_refined_cam_2_x.yaml");
}

}  // namespace
}  // namespace spancal

namespace spancal {
namespace {

// Issue 19: every camera's entry carries the intrinsics its extrinsics were solved with, flagged
// refined or given, in both files; read back from the JSON; absent when the solver left none.
TEST(ExtrinsicsFile, EveryCameraCarriesTheIntrinsicsItWasSolvedWith) {
  ExtrinsicsSolution s = sample();
  s.cameras.push_back(s.cameras[1]);
  s.cameras.back().camera = "cam3";
  for (std::size_t k = 0; k < s.cameras.size(); ++k)
    s.cameras[k].intrinsics = {1600.0 + static_cast<double>(k), 1600.5, 640.25, 512.75, 0,
                               {-0.07, 0.01, 1e-4, -1e-4, 0},   1280,   1024};
  s.cameras[1].intrinsics_refined = true;
  s.cameras.back().intrinsics = CameraIntrinsics{};  // none: not written
  const nlohmann::json j = extrinsicsToJson(s, {"sess", "2026-12-18T00:00:00Z", 2});
  EXPECT_EQ(j["cameras"][0]["intrinsics"]["source"], "given");
  EXPECT_EQ(j["cameras"][1]["intrinsics"]["source"], "refined");
  EXPECT_EQ(j["cameras"][1]["intrinsics"]["camera_matrix"][0][2].get<double>(), 640.25);
  EXPECT_EQ(j["cameras"][1]["intrinsics"]["distortion_coefficients"][0].get<double>(), -0.07);
  EXPECT_FALSE(j["cameras"].back().contains("intrinsics"));
  testing::TempDir dir;
  writeFileAtomically(dir.path() / "e.json", j.dump(2), 0644);
  const ExtrinsicsSolution back = readExtrinsicsJson(dir.path() / "e.json");
  EXPECT_TRUE(back.cameras[1].intrinsics_refined);
  EXPECT_FALSE(back.cameras[0].intrinsics_refined);
  EXPECT_EQ(back.cameras[1].intrinsics.fx, 1601.0);
  EXPECT_EQ(back.cameras[1].intrinsics.cy, 512.75);
  EXPECT_EQ(back.cameras[1].intrinsics.dist.p2, -1e-4);
  EXPECT_EQ(back.cameras.back().intrinsics.fx, 0);
  cv::FileStorage y(extrinsicsToYaml(s, {"sess", "2026-12-18T00:00:00Z", 2}),
                    cv::FileStorage::READ | cv::FileStorage::MEMORY);
  EXPECT_EQ(std::string(y["cameras"][1]["intrinsics_source"]), "refined");
  cv::Mat K;
  y["cameras"][0]["camera_matrix"] >> K;
  EXPECT_EQ(K.at<double>(1, 1), 1600.5);
  // A source other than refined or given is refused, naming the key.
  nlohmann::json bad = j;
  bad["cameras"][0]["intrinsics"]["source"] = "guessed";
  writeFileAtomically(dir.path() / "bad.json", bad.dump(), 0644);
  try {
    readExtrinsicsJson(dir.path() / "bad.json");
    ADD_FAILURE() << "source 'guessed' accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("source"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace spancal
