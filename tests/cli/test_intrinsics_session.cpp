// `spancal intrinsics --session DIR --out OUT` (issue 24): every camera of a session of free
// views only calibrated from its own free views, checked against the truth the images were
// rendered with; the given intrinsics are nominal values (a 3 % focal length error, the centre
// at the image centre, no distortion) the result must not depend on.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "calib/io/intrinsics_file.hpp"
#include "calib/io/json_file.hpp"
#include "calib/io/session.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "cli_run.hpp"
#include "support/free_view_images.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

using testing::CliRun;
CliRun run(const std::string& args) { return testing::runCli(args); }

#define EXPECT_HAS(msg, part) EXPECT_NE((msg).find(part), std::string::npos) << (msg)

CameraIntrinsics truthOf(int k) {
  CameraIntrinsics c = paperIntrinsics(k);
  c.dist.k2 = k == 0 ? 0.05 : -0.03;
  return c;
}

CameraIntrinsics nominal(const CameraIntrinsics& t) {
  CameraIntrinsics n;
  n.width = t.width;
  n.height = t.height;
  n.fx = n.fy = 1.03 * t.fx;
  n.cx = (t.width - 1) / 2.0;
  n.cy = (t.height - 1) / 2.0;
  return n;
}

// cam1 and cam2, 14 free views each rendered with their truth, then one blank view of cam2.
const std::filesystem::path& renderedFolder() {
  static const testing::TempDir dir;
  static const std::filesystem::path folder = [] {
    Session s;
    s.dir = dir.path() / "s";
    s.id = "intrinsics-only";
    s.method = Method::R;
    for (int k = 0; k < 2; ++k) {
      const std::string name = "cam" + std::to_string(k + 1);
      s.cameras.push_back({name, "cameras/" + name + ".yaml", nominal(truthOf(k))});
    }
    s.base_camera = "cam1";
    RenderOptions ro;
    ro.noise_sigma = 1.5;
    ro.blur_sigma_px = 0.7;
    ro.supersample = 8;
    for (int k = 0; k < 2; ++k) {
      const CameraIntrinsics truth = truthOf(k);
      ro.seed = 3 + static_cast<std::uint64_t>(k);
      testing::addRenderedFreeViews(s, s.cameras[static_cast<size_t>(k)].name, 14, ro, &truth,
                                    11 + static_cast<std::uint64_t>(k));
    }
    cv::imwrite((s.dir / "images/blank.png").string(),
                cv::Mat(truthOf(1).height, truthOf(1).width, CV_8U, cv::Scalar(20)));
    s.free_views.push_back({"cam2", "images/blank.png"});
    saveSession(s);
    return s.dir;
  }();
  return folder;
}

std::filesystem::path copyOf(const testing::TempDir& dir) {
  std::filesystem::copy(renderedFolder(), dir.path() / "s",
                        std::filesystem::copy_options::recursive);
  return dir.path() / "s";
}

void edit(const std::filesystem::path& dir, const std::function<void(nlohmann::json&)>& f) {
  nlohmann::json j = readJsonFile(dir / kSessionFile);
  f(j);
  std::ofstream(dir / kSessionFile) << j.dump(2);
}

TEST(CliIntrinsicsSession, EveryCameraFromItsFreeViewsMatchesTheTruthItWasRenderedWith) {
  testing::TempDir dir;
  const auto s = copyOf(dir);
  const auto out = dir.path() / "out";
  const CliRun r = run("intrinsics --session " + s.string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_HAS(r.output, "camera cam1: 14 free view(s) found");
  EXPECT_HAS(r.output, "camera cam2: 14 free view(s) found");
  EXPECT_HAS(r.output, "free view 29 (images/blank.png)");  // refused, and said so
  for (int k = 0; k < 2; ++k) {
    const std::string name = "cam" + std::to_string(k + 1);
    const auto file = out / ("intrinsics_" + name + ".yaml");
    const CameraIntrinsics c = loadIntrinsics(file);
    const auto cov = loadIntrinsicsCovariance(file);
    ASSERT_TRUE(cov.has_value()) << name;
    const CameraIntrinsics t = truthOf(k);
    const double given_error = std::abs(nominal(t).fx - t.fx);  // ~48 px
    const std::array<double, 5> est = {c.fx, c.fy, c.cx, c.cy, c.dist.k1};
    const std::array<double, 5> tru = {t.fx, t.fy, t.cx, t.cy, t.dist.k1};
    const std::array<int, 5> at = {0, 1, 2, 3, 5};  // in the covariance's order
    for (std::size_t i = 0; i < est.size(); ++i) {
      const double sigma = std::sqrt((*cov)(at[i], at[i]));
      EXPECT_GT(sigma, 0) << name << " parameter " << i;
      // Within 4σ of its own 1σ (a small floor for the renderer's bias) — and far from the
      // nominal start (48 px off in fx).
      EXPECT_LT(std::abs(est[i] - tru[i]), 4 * sigma + (i < 4 ? 0.3 : 0.002))
          << name << " parameter " << i << ": " << est[i] << " vs " << tru[i] << " (1σ " << sigma
          << ")";
    }
    // The figures, for the record (docs: what a session of free views reaches).
    std::printf(
        "%s: fx %+.3f px (1σ %.3f), cx %+.3f px (1σ %.3f), cy %+.3f px (1σ %.3f), "
        "k1 %+.5f (1σ %.5f); nominal start fx %+.1f px\n",
        name.c_str(), c.fx - t.fx, std::sqrt((*cov)(0, 0)), c.cx - t.cx, std::sqrt((*cov)(2, 2)),
        c.cy - t.cy, std::sqrt((*cov)(3, 3)), c.dist.k1 - t.dist.k1, std::sqrt((*cov)(5, 5)),
        nominal(t).fx - t.fx);
    EXPECT_LT(std::abs(c.fx - t.fx), given_error / 20) << name;
    EXPECT_NEAR(c.dist.k2, t.dist.k2, 0.05) << name;
    EXPECT_EQ(c.width, t.width);
  }
}

TEST(CliIntrinsicsSession, RefusalsNameTheCameraAndTheFileAndWriteNothing) {
  const auto refusal = [](const std::function<void(const std::filesystem::path&)>& spoil,
                          const std::string& extra = "") {
    testing::TempDir dir;
    const auto s = copyOf(dir);
    spoil(s);
    const auto out = dir.path() / "out";
    CliRun r = run("intrinsics --session " + s.string() + " --out " + out.string() + extra);
    EXPECT_FALSE(std::filesystem::exists(out)) << r.output;
    return r;
  };
  // Too few found views of one camera: named, with its refused views; no file for any camera.
  CliRun few = refusal([](const auto& s) {
    edit(s, [](nlohmann::json& j) {
      nlohmann::json kept = nlohmann::json::array();
      for (const auto& f : j["free_views"])
        if (f["camera"] == "cam1" || kept.size() < 20) kept.push_back(f);
      j["free_views"] = kept;
      j["free_views"].push_back({{"camera", "cam2"}, {"image", "images/blank.png"}});
    });
  });
  EXPECT_EQ(few.exit_code, 1);
  EXPECT_HAS(few.output, "camera 'cam2'");
  EXPECT_HAS(few.output, "at least 10");
  EXPECT_HAS(few.output, "images/blank.png");
  // A missing image, one of the wrong size, bytes that are no image: the file and the camera.
  CliRun missing =
      refusal([](const auto& s) { std::filesystem::remove(s / "images/f003_cam1.png"); });
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_HAS(missing.output, "f003_cam1.png");
  EXPECT_HAS(missing.output, "camera 'cam1'");
  CliRun size = refusal([](const auto& s) {
    cv::imwrite((s / "images/f016_cam2.png").string(), cv::Mat(100, 120, CV_8U));
  });
  EXPECT_HAS(size.output, "f016_cam2.png (camera 'cam2'): image is 120x100");
  CliRun bytes = refusal([](const auto& s) {
    std::ofstream(s / "images/f002_cam1.png") << std::string("\x89PNG\r\n\x1a\n\x00\xff", 10);
  });
  EXPECT_HAS(bytes.output, "f002_cam1.png (camera 'cam1'): not a readable image");
  // A free view of an unknown camera, and a session with placements (spancal solve's).
  CliRun unknown = refusal([](const auto& s) {
    edit(s, [](nlohmann::json& j) { j["free_views"][4]["camera"] = "cam7"; });
  });
  EXPECT_HAS(unknown.output, "free_views[4].camera: free view 5: unknown camera 'cam7'");
  CliRun placed = refusal([](const auto& s) {
    edit(s, [](nlohmann::json& j) {
      j["rod"] = {{"groups",
                   {{{"name", "A"}, {"offset_mm", 0}, {"cameras", {"cam1"}}},
                    {{"name", "B"}, {"offset_mm", 2340}, {"cameras", {"cam2"}}}}}};
      j["placements"] = {{{"index", 0},
                          {"views",
                           {{{"camera", "cam1"}, {"group", "A"}, {"image", "images/p0.png"}},
                            {{"camera", "cam2"}, {"group", "B"}, {"image", "images/p1.png"}}}}}};
    });
  });
  EXPECT_HAS(placed.output, "the session has 1 placement(s): spancal solve calibrates it");
  // Images and a session at once: a usage error.
  EXPECT_EQ(refusal([](const auto&) {}, " images/x.png").exit_code, 2);
  // And `spancal solve` refuses a session of free views only, saying what calibrates it.
  testing::TempDir dir;
  const CliRun solve = run("solve " + copyOf(dir).string());
  EXPECT_NE(solve.exit_code, 0);
  EXPECT_HAS(solve.output, "spancal intrinsics --session");
}

}  // namespace
}  // namespace spancal
