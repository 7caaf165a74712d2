// spancal report and spancal focus as a user runs them: the report file for a simulated
// session (with a diff against a previous extrinsics file and the daemon's gates), refusals
// with a message, and the focus helper on in-process fake cameras.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "calib/io/extrinsics_file.hpp"
#include "calib/io/result_record.hpp"
#include "cli_run.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

using testing::CliRun;
CliRun run(const std::string& args) { return testing::runCli(args); }

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t i = s.find(what); i != std::string::npos; i = s.find(what, i + 1)) ++n;
  return n;
}

TEST(CliReport, WritesASelfContainedReportWithTheDiffAndTheGates) {
  testing::TempDir dir;
  const auto s = dir.path() / "s";
  ASSERT_EQ(run("simulate rod --out " + s.string() + " --placements 2 --seed 6").exit_code, 0);
  // A previous calibration: solve, then move cam2 by 2 mm along x in the file.
  ASSERT_EQ(run("solve " + s.string()).exit_code, 0);
  ExtrinsicsMetadata meta;
  ExtrinsicsSolution prev = readExtrinsicsJson(s / kExtrinsicsJson, &meta);
  prev.cameras[1].T_base_cam.translation().x() += 2.0;
  std::filesystem::create_directories(dir.path() / "prev");
  writeExtrinsics(dir.path() / "prev", prev, {"old", "2026-01-01T00:00:00Z", 3});
  const auto out = dir.path() / "r.html";
  const CliRun r = run("report " + s.string() + " --out " + out.string() + " --previous " +
                       (dir.path() / "prev" / kExtrinsicsJson).string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("quality gates: FAIL"), std::string::npos) << r.output;
  // Two placements: fewer views per camera than the daemon's default gate (3) wants.
  EXPECT_NE(r.output.find("cam2 min_views_per_camera: 2 (limit 3)"), std::string::npos) << r.output;
  const std::string html = slurp(out);
  EXPECT_EQ(count(html, "<svg "), 11u);  // 2 rig views, placements, 4 per camera
  EXPECT_EQ(count(html, "data:image/png;base64,"), 2u);
  for (const char* external : {"href=\"http", "src=", "<link", "url("})
    EXPECT_EQ(html.find(external), std::string::npos)
        << "refers to something outside: " << external;
  EXPECT_NE(html.find("data-key=\"diff.cam2.mm\">2.0000<"), std::string::npos);
  EXPECT_NE(html.find("data-key=\"committed_revision\">revision 1<"), std::string::npos);
  EXPECT_NE(html.find("data-key=\"verdict\">FAIL<"), std::string::npos);
}

TEST(CliReport, ADaemonSessionGivesTheCommittedRevisionAndItsHistoryTheDiff) {
  testing::TempDir dir;
  const auto s = dir.path() / "s";
  ASSERT_EQ(run("simulate rod --out " + s.string() + " --placements 2 --seed 8").exit_code, 0);
  ASSERT_EQ(run("solve " + s.string()).exit_code, 0);
  ExtrinsicsMetadata meta;
  ExtrinsicsSolution prev = readExtrinsicsJson(s / kExtrinsicsJson, &meta);
  prev.cameras[1].T_base_cam.translation().z() -= 0.5;
  // Older and newer history entries: the newest is the previous calibration.
  std::filesystem::create_directories(dir.path() / "h7");
  std::filesystem::create_directories(dir.path() / "h8");
  writeExtrinsics(dir.path() / "h7", prev, {"older", "2026-01-01T00:00:00Z", 7});
  prev.cameras[1].T_base_cam.translation().z() -= 0.5;
  writeExtrinsics(dir.path() / "h8", prev, {"old", "2026-01-02T00:00:00Z", 8});
  std::filesystem::create_directories(s / "history");
  std::filesystem::copy_file(dir.path() / "h7" / kExtrinsicsJson, s / "history" / "r000007.json");
  std::filesystem::copy_file(dir.path() / "h8" / kExtrinsicsJson, s / "history" / "r000008.json");
  std::ofstream(s / "result.json") << R"({"session_id": "x", "outcome": "committed",
                                          "committed_revision": 9})";
  const CliRun r = run("report " + s.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string html = slurp(s / "report.html");
  EXPECT_NE(html.find("data-key=\"committed_revision\">revision 9<"), std::string::npos);
  EXPECT_NE(html.find("data-key=\"diff.cam2.mm\">1.0000<"), std::string::npos);
  // Not a committed revision (no SHA256SUMS beside it, no result record): the diff says so.
  EXPECT_NE(html.find("r000008.json — a loose file, not a committed revision (revision 8"),
            std::string::npos);
}

// The solve's record is the report's source: a solved session reports without solving — with its
// images removed after the solve it could not be solved again — and its figures are the solve's.
TEST(CliReport, ASolvedSessionIsReportedFromItsRecordWithoutSolving) {
  testing::TempDir dir;
  const auto s = dir.path() / "s";
  ASSERT_EQ(run("simulate rod --out " + s.string() + " --placements 2 --seed 6").exit_code, 0);
  const CliRun solved = run("solve " + s.string());
  ASSERT_EQ(solved.exit_code, 0) << solved.output;
  EXPECT_NE(solved.output.find("wrote " + (s / kResultRecordFile).string()), std::string::npos)
      << solved.output;
  const ResultRecord rec = readResultRecord(s / kResultRecordFile);
  std::filesystem::remove_all(s / "images");
  const CliRun r = run("report " + s.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("solving the session"), std::string::npos) << r.output;
  double ss = 0;
  int n = 0;
  for (const auto& c : rec.solution.cameras) {
    ss += c.rms_px * c.rms_px * c.points;
    n += c.points;
  }
  char fit[64];
  std::snprintf(fit, sizeof fit, "fit rms %.4f px", std::sqrt(ss / n));
  EXPECT_NE(r.output.find(fit), std::string::npos) << fit << "\n" << r.output;
  const std::string html = slurp(s / "report.html");
  EXPECT_EQ(count(html, "data:image/png;base64,"), 0u);
  EXPECT_NE(html.find("is not there (removed after the solve?)"), std::string::npos);
  // Without the record the session must be solved, and cannot be: it says so and fails.
  std::filesystem::remove(s / kResultRecordFile);
  const CliRun unsolved = run("report " + s.string());
  EXPECT_EQ(unsolved.exit_code, 1) << unsolved.output;
  EXPECT_NE(unsolved.output.find("no solution.json: solving the session"), std::string::npos)
      << unsolved.output;
}

TEST(CliReport, ASessionWithoutAMatchingRecordIsSolvedAndSaysSo) {
  testing::TempDir dir;
  const auto s = dir.path() / "s";
  ASSERT_EQ(run("simulate rod --out " + s.string() + " --placements 2 --seed 6").exit_code, 0);
  const CliRun fresh = run("report " + s.string());
  ASSERT_EQ(fresh.exit_code, 0) << fresh.output;
  EXPECT_NE(fresh.output.find("no solution.json: solving the session"), std::string::npos)
      << fresh.output;
  ASSERT_EQ(run("solve " + s.string()).exit_code, 0);
  // session.json edited after the solve: the record is not its result.
  std::ofstream(s / "session.json", std::ios::app) << "\n";
  const CliRun edited = run("report " + s.string());
  ASSERT_EQ(edited.exit_code, 0) << edited.output;
  EXPECT_NE(edited.output.find("solution.json is not this session's result: session.json or its "
                               "list of images changed since the solve"),
            std::string::npos)
      << edited.output;
  EXPECT_NE(edited.output.find(": solving the session"), std::string::npos) << edited.output;
  // A record that cannot be read is an error naming it and the key, not a reason to solve.
  std::string text = slurp(s / kResultRecordFile);
  text.replace(text.find("\"format\": \"spancal-result\""), 26, "\"format\": 7");
  std::ofstream(s / kResultRecordFile) << text;
  const CliRun broken = run("report " + s.string());
  EXPECT_EQ(broken.exit_code, 1) << broken.output;
  EXPECT_NE(broken.output.find((s / kResultRecordFile).string() + ": format: expected a string"),
            std::string::npos)
      << broken.output;
  EXPECT_EQ(broken.output.find("solving the session"), std::string::npos) << broken.output;
}

TEST(CliReport, RefusesAMissingSessionWithAMessage) {
  const CliRun r = run("report /nonexistent/session");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("/nonexistent/session"), std::string::npos) << r.output;
}

TEST(CliFocus, PrintsLiveFiguresForFakeCameras) {
  // 2 frames/s: the frame timeout is 2/fps + 200 ms = 1.2 s. At 10/s (400 ms) a loaded machine
  // (a package build beside the suite) missed a fake camera's rendered frame once.
  const CliRun r = run("focus --fake 3 --frames 3 --fps 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(count(r.output, "focus update "), 3u) << r.output;
  // Camera 0 shows the sharp target, camera 1 the blurred one, camera 2 a flat grey image.
  const auto line = [&](const std::string& cam) {
    const size_t at = r.output.rfind("  " + cam + " ");
    return at == std::string::npos ? std::string()
                                   : r.output.substr(at, r.output.find('\n', at) - at);
  };
  const std::string f0 = line("fake0"), f1 = line("fake1"), f2 = line("fake2");
  EXPECT_NE(f0.find("found (49)"), std::string::npos) << f0;
  EXPECT_NE(f2.find("not found"), std::string::npos) << f2;
  EXPECT_NE(f2.find("underexposed"), std::string::npos) << f2;
  double s0 = 0, s1 = 0;
  ASSERT_EQ(std::sscanf(f0.c_str(), " fake0 %lf", &s0), 1) << f0;
  ASSERT_EQ(std::sscanf(f1.c_str(), " fake1 %lf", &s1), 1) << f1;
  EXPECT_LT(s0, 1.0);
  EXPECT_GT(s1, 2.0);  // rendered with σ = 3 px
}

TEST(CliFocus, NeedsCamerasToLookAt) {
  const CliRun r = run("focus --frames 1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("--config FILE"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace spancal
