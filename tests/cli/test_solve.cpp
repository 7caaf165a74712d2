// `spancal solve` from the result record (issue 19 item 1, issue 20): one summary for both
// methods whose every figure is the record's (solution.json), and the calibration's files as a
// commit writes them — extrinsics, a model file per camera and SHA256SUMS — that load.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>
#include <string>

#include "calib/io/camera_model_file.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "calib/io/intrinsics_file.hpp"
#include "calib/io/json_file.hpp"
#include "calib/io/result_record.hpp"
#include "calib/io/session.hpp"
#include "cli_run.hpp"
#include "daemon/mrcal_check.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

namespace fs = std::filesystem;
using testing::CliRun;

std::string num(const std::string& pattern) { return "(" + pattern + ")"; }
const std::string kNum = num(R"(-?[0-9]+\.[0-9]+)");
const std::string kSp = " +";

std::string escaped(const std::string& s) {
  return std::regex_replace(s, std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)");
}

// The line of the output that matches `pattern` (a whole line); fails the test when none does.
std::smatch lineOf(const std::string& output, const std::string& pattern) {
  std::smatch m;
  EXPECT_TRUE(std::regex_search(output, m, std::regex("(^|\n)" + pattern + "\n")))
      << "no line /" << pattern << "/ in\n"
      << output;
  return m;
}
double at(const std::smatch& m, int i) {
  return m.size() > static_cast<size_t>(i) ? std::stod(m[i]) : NAN;
}

// Every figure of the summary equals the record's, to the digits printed.
void expectPrintsTheRecord(const std::string& out, const ResultRecord& r) {
  ASSERT_GE(r.stages.size(), 2u);
  const RecordStage& first = r.stages.front();
  for (size_t k = 0; k < r.solution.cameras.size(); ++k) {
    const CameraExtrinsics& c = r.solution.cameras[k];
    const std::string tuple = R"(\( *)" + kNum + kSp + kNum + kSp + kNum + R"(\))";
    const std::smatch m = lineOf(out, "  " + escaped(c.camera) + kSp + tuple + " " + tuple + " " +
                                          tuple + kSp + kNum + kSp + kNum + " mm");
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(at(m, 2 + i), c.T_base_cam.translation()(i), 6e-4) << c.camera;
      EXPECT_NEAR(at(m, 5 + i), c.sigma_translation_mm(i), 6e-4) << c.camera;
      EXPECT_NEAR(at(m, 8 + i), c.sigma_rotation_arcsec(i), 6e-3) << c.camera;
    }
    EXPECT_NEAR(at(m, 11), c.rms_px, 6e-5) << c.camera;
    EXPECT_NEAR(at(m, 12), first.cameras[k].translation_change_mm, 6e-4) << c.camera;
    if (c.has_budget) {
      const std::string part = kNum + "/" + kNum;
      const std::smatch b = lineOf(out, "  " + escaped(c.camera) + kSp + part + "  " + part + "  " +
                                            part + "  " + part + " = " + part);
      EXPECT_NEAR(at(b, 2), c.budget.noise_mm, 6e-5);
      EXPECT_NEAR(at(b, 4), c.budget.intrinsics_mm, 6e-5);
      EXPECT_NEAR(at(b, 10), c.budget.total_mm, 6e-5);
      EXPECT_NEAR(at(b, 11), c.budget.total_arcsec, 6e-3);
    }
  }
  const std::smatch s0 = lineOf(out, "  sigma0 " + kNum + " px, dof ([0-9]+)");
  EXPECT_NEAR(at(s0, 2), r.solution.sigma0_px, 6e-5);
  EXPECT_EQ(at(s0, 3), r.solution.dof);
  // Each stage, each camera, in the record's order: its rms and the final pose's change from it.
  const auto from = out.find("\nstages (");
  ASSERT_NE(from, std::string::npos) << out;
  std::istringstream lines(out.substr(from + 1, out.find("\n\n", from + 1) - from - 1));
  std::string line;
  std::getline(lines, line);  // the heading
  for (const auto& st : r.stages)
    for (size_t k = 0; k < st.cameras.size(); ++k) {
      const auto& c = st.cameras[k];
      ASSERT_TRUE(std::getline(lines, line)) << "no line for " << st.name << " " << c.camera;
      const std::string lead = k == 0 ? "  " + escaped(st.name) + kSp : std::string(21, ' ');
      std::smatch m;
      ASSERT_TRUE(std::regex_match(line, m,
                                   std::regex(lead + escaped(c.camera) + kSp + kNum + " px" + kSp +
                                              kNum + " mm" + kSp + kNum + " arcsec")))
          << line;
      EXPECT_NEAR(at(m, 1), c.rms_px, 6e-5) << st.name << " " << c.camera;
      EXPECT_NEAR(at(m, 2), c.translation_change_mm, 6e-5) << st.name << " " << c.camera;
      EXPECT_NEAR(at(m, 3), c.rotation_change_arcsec, 6e-3) << st.name << " " << c.camera;
    }
  for (const auto& c : r.model_fit.cameras) {
    const std::smatch m =
        lineOf(out, "  " + escaped(c.camera) + " +sigma0 " + kNum + " px \\(" + kNum +
                        "× predicted\\), imaged size " + num(R"([-+][0-9.]+)") + " %");
    EXPECT_NEAR(at(m, 2), c.sigma0_px, 6e-5);
    EXPECT_NEAR(at(m, 3), c.chi2_ratio, 6e-3);
  }
  EXPECT_NE(out.find(std::string("model-fit gate: ") + (r.model_fit.pass ? "pass" : "REFUSED")),
            std::string::npos);
  if (r.leave_one_out.run) {
    const std::smatch m =
        lineOf(out, "leave-one-placement-out: prediction rms " + kNum + " px \\(fitted " + kNum +
                        " px\\) over ([0-9]+) placements; extrinsics move up to " + kNum +
                        " mm / " + kNum + " arcsec");
    EXPECT_NEAR(at(m, 2), r.leave_one_out.prediction_rms_px, 6e-5);
    EXPECT_NEAR(at(m, 3), r.leave_one_out.fitted_rms_px, 6e-5);
    EXPECT_NEAR(at(m, 5), r.leave_one_out.max_shift_mm, 6e-5);
    EXPECT_NEAR(at(m, 6), r.leave_one_out.max_shift_arcsec, 6e-3);
  }
  // The method's check: its title, every row's cells and its headline, as the record has them.
  const RecordCheckTable& t = r.method_check;
  EXPECT_NE(out.find("\n" + t.title + ":\n"), std::string::npos) << out;
  ASSERT_FALSE(t.rows.empty()) << t.unavailable;
  for (const auto& row : t.rows) {
    std::string pattern = " ";
    for (const auto& cell : row) pattern += " +" + escaped(cell);
    lineOf(out, pattern);
  }
  EXPECT_NE(out.find("\n  " + t.headline + "\n"), std::string::npos) << out;
}

// The calibration's files in `dir`: the manifest checks, the extrinsics are the record's, each
// camera's OpenCV YAML loads as intrinsics equal to the record's model of it, and python3-mrcal
// projects with its .cameramodel as spancal's model does.
void expectModelFiles(const fs::path& dir, const ResultRecord& r, const fs::path& work) {
  ASSERT_EQ(std::system(("cd '" + dir.string() + "' && sha256sum --quiet -c SHA256SUMS").c_str()),
            0);
  const ExtrinsicsSolution e = readExtrinsicsJson(dir / kExtrinsicsJson);
  ASSERT_EQ(e.cameras.size(), r.solution.cameras.size());
  for (size_t k = 0; k < e.cameras.size(); ++k) {
    const CameraExtrinsics& c = r.solution.cameras[k];
    EXPECT_EQ(e.cameras[k].T_base_cam.matrix(), c.T_base_cam.matrix());
    const CameraIntrinsics m = loadIntrinsics(dir / (cameraModelStem(c.camera) + ".yaml"));
    EXPECT_EQ(m.linearArray(), c.intrinsics.linearArray()) << c.camera;
    EXPECT_EQ(m.dist.asArray(), c.intrinsics.dist.asArray()) << c.camera;
    // 25 points across the image at 1–2 m, in the base frame.
    std::vector<Eigen::Vector3d> p_base;
    std::vector<Eigen::Vector2d> px;
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 5; ++j) {
        const Eigen::Vector2d xn = c.intrinsics.pixelToNormalised(
            {c.intrinsics.width * (0.1 + 0.2 * i), c.intrinsics.height * (0.1 + 0.2 * j)});
        const double z = 1000 + 250 * ((i + j) % 5);
        p_base.push_back(c.T_base_cam * Eigen::Vector3d(xn.x() * z, xn.y() * z, z));
        px.push_back(c.intrinsics.project(c.T_base_cam.inverse() * p_base.back()));
      }
    const fs::path model = dir / (cameraModelStem(c.camera) + ".cameramodel");
    if (c.intrinsics.skew != 0) {  // mrcal's OpenCV models have none: the file is left out
      EXPECT_FALSE(fs::exists(model)) << model;
      continue;
    }
    const testing::MrcalProjection mp = testing::mrcalProject(model, p_base, work);
    if (!testing::requireMrcal(mp)) continue;
    ASSERT_EQ(mp.px.size(), px.size()) << mp.error;
    double worst = 0;
    for (size_t i = 0; i < px.size(); ++i) worst = std::max(worst, (mp.px[i] - px[i]).norm());
    std::printf("%s: mrcal vs spancal, %zu points: largest difference %.3g px\n", c.camera.c_str(),
                px.size(), worst);
    EXPECT_LT(worst, 1e-6) << c.camera;
  }
}

TEST(CliSolve, MethodRPrintsTheRecordAndWritesTheModelFiles) {
  testing::TempDir dir;
  const fs::path d = dir.path() / "r";
  ASSERT_EQ(
      testing::runCli("simulate rod --out " + d.string() + " --placements 2 --seed 4").exit_code,
      0);
  // Stated tolerances: the summary shows the refined inputs and the budget's intrinsics part.
  nlohmann::json j = readJsonFile(d / kSessionFile);
  j["tolerances"] = {{"intrinsics_sigma", {{"fx", 0.3}, {"fy", 0.3}, {"cx", 0.3}, {"cy", 0.3}}}};
  std::ofstream(d / kSessionFile) << j.dump(2);
  const CliRun solve = testing::runCli("solve " + d.string());
  ASSERT_EQ(solve.exit_code, 0) << solve.output;
  const ResultRecord r = readResultRecord(d / kResultRecordFile);
  EXPECT_EQ(r.stages.front().name, "closed form");
  EXPECT_NE(solve.output.find("extrinsics T_base_cam (base cam1), joint adjustment over 4 views "
                              "(vs the closed form):"),
            std::string::npos)
      << solve.output;
  EXPECT_NE(solve.output.find("scale of the target 1.0"), std::string::npos) << solve.output;
  expectPrintsTheRecord(solve.output, r);
  // The refined inputs: each refined camera's shifts, in prior σ.
  for (const auto& c : r.solution.cameras) {
    ASSERT_TRUE(c.intrinsics_refined) << c.camera;
    const std::smatch m =
        lineOf(solve.output, "  " + c.camera + " +fx " + num(R"([-+][0-9.]+)") + "σ fy .*");
    EXPECT_NEAR(at(m, 2), c.intrinsics_shift_sigma[0], 6e-3) << c.camera;
  }
  expectModelFiles(d, r, dir.path());
}

TEST(CliSolve, MethodLPrintsTheRecordAndWritesTheModelFilesToOut) {
  testing::TempDir dir;
  const fs::path d = dir.path() / "l", out = dir.path() / "models";
  ASSERT_EQ(
      testing::runCli("simulate line --out " + d.string() + " --placements 6 --seed 3").exit_code,
      0);
  const CliRun solve = testing::runCli("solve " + d.string() + " --out " + out.string());
  ASSERT_EQ(solve.exit_code, 0) << solve.output;
  const ResultRecord r = readResultRecord(d / kResultRecordFile);
  EXPECT_EQ(r.stages.front().name, "linear solution");
  EXPECT_NE(solve.output.find("bundle adjustment over"), std::string::npos) << solve.output;
  expectPrintsTheRecord(solve.output, r);
  // --out: the calibration's files there, the record among them (SHA256SUMS lists it) and in
  // the session folder (where `spancal report` reads it), the same bytes.
  EXPECT_FALSE(fs::exists(d / kExtrinsicsJson));
  ASSERT_TRUE(fs::exists(out / kResultRecordFile));
  std::ifstream a(out / kResultRecordFile), b(d / kResultRecordFile);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(a), {}),
            std::string(std::istreambuf_iterator<char>(b), {}));
  expectModelFiles(out, r, dir.path());
  for (const auto& c : r.solution.cameras) {  // the simulated bar rig's cameras have skew
    if (c.intrinsics.skew == 0) continue;
    EXPECT_NE(solve.output.find("note: no " + cameraModelStem(c.camera) + ".cameramodel: "),
              std::string::npos)
        << solve.output;
  }
  // An --out that cannot be a folder refuses, naming it.
  std::ofstream(dir.path() / "a-file") << "x";
  const CliRun bad = testing::runCli("solve " + d.string() + " --no-leave-one-out --out " +
                                     (dir.path() / "a-file").string());
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("--out " + (dir.path() / "a-file").string()), std::string::npos)
      << bad.output;
}

}  // namespace
}  // namespace spancal
