// Issue 19 items 5 and 6 through the real service on the rendered two-camera rod rig
// (rendered_rod_rig.hpp), with [session] auto_commit = false:
// - one 1σ (docs/conventions.md): for one solved session, cam2's 1σ is the same number in the
//   quality gate (result.json and the report's gate row), the error budget's total (the committed
//   extrinsics.json, the report, `spancal solve`), `spancal compare` and `status` (JSON and the
//   client's printout), translation first everywhere;
// - review before commit: the report exists and status names it while the session awaits
//   `commit`; after the commit it names the committed revision;
// - the last check says which revision it checked and is stale once another is committed.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>
#include <vector>

#include "calib/io/extrinsics_file.hpp"
#include "cli/cli_run.hpp"
#include "rendered_rod_rig.hpp"
#include "service_harness.hpp"

namespace spancal::daemon {
namespace {

using nlohmann::json;
using namespace spancal::testing;
namespace fs = std::filesystem;

std::string readText(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The text of the report cell with data-key `key` ("" when there is none).
std::string cell(const std::string& html, const std::string& key) {
  const std::string open = "data-key=\"" + key + "\">";
  const auto a = html.find(open);
  if (a == std::string::npos) return "";
  const auto b = html.find('<', a + open.size());
  return html.substr(a + open.size(), b - a - open.size());
}

// The first match of `re` in `text`, its groups as numbers (empty when it does not match).
std::vector<double> numbers(const std::string& text, const std::string& re) {
  std::smatch m;
  std::vector<double> out;
  if (!std::regex_search(text, m, std::regex(re))) return out;
  for (std::size_t i = 1; i < m.size(); ++i) out.push_back(std::stod(m[i]));
  return out;
}

json cameraIn(const json& cameras, const std::string& name) {
  if (cameras.is_array())
    for (const auto& c : cameras)
      if (c.value("name", "") == name) return c;
  return json();
}

json gateCheck(const json& result, const std::string& gate, const std::string& subject) {
  if (result.contains("gates") && result["gates"].contains("checks"))
    for (const auto& c : result["gates"]["checks"])
      if (c.value("gate", "") == gate && c.value("subject", "") == subject) return c;
  return json();
}

struct Sigma {
  double mm = 0, arcsec = 0;
};

// A printed figure equals the exact one to its printed digits (half a unit of the last, plus
// the double's own rounding).
void expectPrinted(double printed, double exact, int decimals, const std::string& where) {
  EXPECT_NEAR(printed, exact, 0.5 * std::pow(10.0, -decimals) + 1e-12) << where;
}

class ServiceReview : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string text = rig.configText("max_rms_px = 0.5\nmin_views_per_camera = 3\n") +
                       "auto_commit = false\n[check]\nplacements = 1\n";
    DaemonConfig config = parseConfig(text, rig.dir.path() / "spancald.toml");
    ASSERT_FALSE(config.behaviour.auto_commit);
    ServiceParts parts;
    parts.frames = std::make_unique<SessionFrames>(rig.session);
    parts.detector = std::make_unique<MethodDetector>(config);
    parts.solver = std::make_unique<MethodSolver>();
    running = std::make_unique<Running>(std::move(config), std::move(parts));
    client = std::make_unique<ControlClient>(running->config.control.socket.string());
    ASSERT_TRUE(client->connected());
  }

  std::string socket() const { return running->config.control.socket.string(); }

  // A calibration session up to awaiting-commit with its report written; the status then.
  json solveToReview() {
    const json a = request(*client, R"({"cmd":"start"})");
    EXPECT_EQ(a["ok"], true) << a.dump();
    runPlan(*running, *client);
    return waitStatus(
        *client,
        [](const json& j) {
          return j["phase"] != "solving" && j["phase"] != "capturing" &&
                 (j["phase"] != "awaiting-commit" ||
                  (j.contains("solved") && j["solved"].contains("report") &&
                   j["solved"]["report"].value("state", "") != "writing"));
        },
        120);
  }

  json commit(int revision) {
    const json a = request(*client, R"({"cmd":"commit"})");
    EXPECT_EQ(a["ok"], true) << a.dump();
    return waitStatus(
        *client,
        [&](const json& j) {
          return j["phase"] == "idle" && j["committed"].is_object() &&
                 j["committed"].value("revision", 0) == revision;
        },
        60);
  }

  Rig rig;
  std::unique_ptr<Running> running;
  std::unique_ptr<ControlClient> client;
};

TEST_F(ServiceReview, OneSigmaEverywhereReportBeforeCommitAndAStaleCheck) {
  const std::string cam = rig.session.cameras[1].name;  // the non-base camera
  // --- Solved, awaiting commit: the report is there and status names it.
  const json review = solveToReview();
  ASSERT_EQ(review["phase"], "awaiting-commit") << review.dump();
  const std::string id = review["session_id"];
  ASSERT_TRUE(review.contains("solved")) << review.dump();
  EXPECT_EQ(review["solved"]["session_id"], id);
  const json report = review["solved"].value("report", json::object());
  ASSERT_EQ(report.value("state", ""), "written") << review.dump();
  const fs::path report_path = report.value("path", "");
  EXPECT_EQ(report_path, running->config.sessions.dir / id / "report.html");
  ASSERT_TRUE(fs::is_regular_file(report_path)) << report_path;
  EXPECT_FALSE(fs::exists(running->config.output.dir / kExtrinsicsJson)) << "nothing committed";
  const std::string html_before = readText(report_path);
  EXPECT_EQ(cell(html_before, "committed_revision"), "none in the session directory");
  const json st_cam = cameraIn(review["solved"]["cameras"], cam);
  ASSERT_TRUE(st_cam.is_object()) << review.dump();
  const Sigma status_sigma{st_cam["sigma_translation_mm"].get<double>(),
                           st_cam["sigma_rotation_arcsec"].get<double>()};
  ASSERT_GT(status_sigma.mm, 0);
  ASSERT_GT(status_sigma.arcsec, 0);
  std::printf("%s 1σ in status: %.6f mm / %.4f arcsec\n", cam.c_str(), status_sigma.mm,
              status_sigma.arcsec);
  // The client prints it, and the report's path.
  const CliRun printed = runCli("status --socket " + socket());
  ASSERT_EQ(printed.exit_code, 0) << printed.output;
  std::printf("spancal status while awaiting commit:\n%s", printed.output.c_str());
  EXPECT_NE(printed.output.find("next: review the report, then `spancal commit`"),
            std::string::npos)
      << printed.output;
  EXPECT_NE(printed.output.find("report: " + report_path.string() + " (written)"),
            std::string::npos)
      << printed.output;
  const auto ps = numbers(printed.output, "solved: session [^\n]*\n(?:  [^\n]*\n)*?  " + cam +
                                              " 1σ ([0-9.]+) mm / ([0-9.]+)″");
  ASSERT_EQ(ps.size(), 2u) << printed.output;
  expectPrinted(ps[0], status_sigma.mm, 4, "status printout, mm");
  expectPrinted(ps[1], status_sigma.arcsec, 2, "status printout, arcsec");
  // The report reviewed: the gate rows and the budget's total, translation first.
  const auto gate_mm =
      numbers(cell(html_before, "gate.max_sigma_translation_mm." + cam), "^([0-9.]+) mm$");
  const auto gate_arcsec =
      numbers(cell(html_before, "gate.max_sigma_rotation_arcsec." + cam), "^([0-9.]+)″$");
  const auto budget =
      numbers(cell(html_before, "camera." + cam + ".budget.total"), "^([0-9.]+) / ([0-9.]+)$");
  ASSERT_EQ(gate_mm.size(), 1u) << cell(html_before, "gate.max_sigma_translation_mm." + cam);
  ASSERT_EQ(gate_arcsec.size(), 1u) << cell(html_before, "gate.max_sigma_rotation_arcsec." + cam);
  ASSERT_EQ(budget.size(), 2u) << cell(html_before, "camera." + cam + ".budget.total");
  expectPrinted(gate_mm[0], status_sigma.mm, 4, "report gate row, mm");
  expectPrinted(gate_arcsec[0], status_sigma.arcsec, 4, "report gate row, arcsec");
  expectPrinted(budget[0], status_sigma.mm, 4, "report budget total, mm");
  expectPrinted(budget[1], status_sigma.arcsec, 2, "report budget total, arcsec");

  // --- Commit: the gate's value, the committed budget total and status agree exactly.
  const json done = commit(1);
  ASSERT_EQ(done["committed"].value("revision", 0), 1) << done.dump();
  const json result = json::parse(readText(running->config.sessions.dir / id / "result.json"));
  const json gt = gateCheck(result, "max_sigma_translation_mm", cam);
  const json gr = gateCheck(result, "max_sigma_rotation_arcsec", cam);
  ASSERT_TRUE(gt.is_object() && gr.is_object()) << result.dump();
  EXPECT_DOUBLE_EQ(gt["value"].get<double>(), status_sigma.mm);
  EXPECT_DOUBLE_EQ(gr["value"].get<double>(), status_sigma.arcsec);
  const json ext = json::parse(readText(running->config.output.dir / kExtrinsicsJson));
  const json ext_cam = cameraIn(ext["cameras"], cam);
  ASSERT_TRUE(ext_cam.contains("error_budget")) << ext_cam.dump();
  EXPECT_NEAR(ext_cam["error_budget"]["total"]["translation_mm"].get<double>(), status_sigma.mm,
              1e-9 * status_sigma.mm);
  EXPECT_NEAR(ext_cam["error_budget"]["total"]["rotation_arcsec"].get<double>(),
              status_sigma.arcsec, 1e-9 * status_sigma.arcsec);
  // Not the largest axis: that reading would pass a limit the camera's 1σ does not meet.
  const ExtrinsicsSolution committed =
      readExtrinsicsJson(running->config.output.dir / kExtrinsicsJson);
  for (const auto& c : committed.cameras)
    if (c.camera == cam) {
      std::printf("%s largest axis (the gates' reading before issue 19): %.4f mm / %.2f arcsec\n",
                  cam.c_str(), c.sigma_translation_mm.maxCoeff(),
                  c.sigma_rotation_arcsec.maxCoeff());
      EXPECT_LT(c.sigma_translation_mm.maxCoeff(), 0.99 * status_sigma.mm)
          << "per-axis 1σ " << c.sigma_translation_mm.transpose();
    }
  const json after = currentStatus(*client);
  const json committed_cam = cameraIn(after["committed"].value("cameras", json()), cam);
  ASSERT_TRUE(committed_cam.is_object()) << after.dump();
  EXPECT_NEAR(committed_cam["sigma_translation_mm"].get<double>(), status_sigma.mm,
              1e-9 * status_sigma.mm);
  EXPECT_NEAR(committed_cam["sigma_rotation_arcsec"].get<double>(), status_sigma.arcsec,
              1e-9 * status_sigma.arcsec);
  // The report is written again after the commit and names the revision.
  EXPECT_TRUE(
      waitFor([&] { return cell(readText(report_path), "committed_revision") == "revision 1"; },
              std::chrono::seconds(60)))
      << cell(readText(report_path), "committed_revision");

  // --- `spancal compare` on the committed revision and the rendered truth.
  const CliRun compared = runCli("compare " + rig.session.dir.string() + " --revision " +
                                 running->config.output.dir.string());
  EXPECT_EQ(compared.exit_code, 0) << compared.output;
  EXPECT_NE(compared.output.find("t err mm"), std::string::npos) << compared.output;
  const auto cr =
      numbers(compared.output, "\n" + cam +
                                   " +([0-9.]+) +([0-9.]+) +([0-9.]+) +([0-9.]+) +([0-9.]+) "
                                   "+([0-9.]+)\n");
  ASSERT_EQ(cr.size(), 6u) << compared.output;
  expectPrinted(cr[1], status_sigma.mm, 4, "compare, mm");
  expectPrinted(cr[4], status_sigma.arcsec, 2, "compare, arcsec");

  // --- `spancal solve` of the recorded session prints the same budget total.
  const fs::path again = rig.dir.path() / "again";
  fs::copy(running->config.sessions.dir / id, again, fs::copy_options::recursive);
  const CliRun solved = runCli("solve --no-leave-one-out " + again.string());
  ASSERT_EQ(solved.exit_code, 0) << solved.output;
  EXPECT_NE(solved.output.find("error budget (1σ, mm / arcsec)"), std::string::npos)
      << solved.output;
  const auto sb = numbers(solved.output, "\n  " + cam + " [^\n]*= ([0-9.]+)/([0-9.]+)\n");
  ASSERT_EQ(sb.size(), 2u) << solved.output;
  // Solved again (the same data, the same method): equal to the printed digits up to one unit.
  EXPECT_NEAR(sb[0], status_sigma.mm, 1.5e-4) << solved.output;
  EXPECT_NEAR(sb[1], status_sigma.arcsec, 1.5e-2) << solved.output;

  // --- A check of revision 1: it says so, and is not stale.
  const json started = request(*client, R"({"cmd":"check"})");
  ASSERT_EQ(started["ok"], true) << started.dump();
  runPlan(*running, *client);
  const json checked = waitStatus(
      *client, [](const json& j) { return j["phase"] == "idle" && j["last_check"].is_object(); },
      120);
  const json lc = checked["last_check"];
  EXPECT_EQ(lc.value("committed_revision", 0), 1) << lc.dump();
  EXPECT_EQ(lc.value("stale", true), false) << lc.dump();
  const CliRun fresh = runCli("status --socket " + socket());
  EXPECT_NE(fresh.output.find(", revision 1): "), std::string::npos) << fresh.output;
  EXPECT_EQ(fresh.output.find("STALE"), std::string::npos) << fresh.output;

  // --- Revision 2 committed: the check of revision 1 is stale, said in JSON and printed.
  const json second = solveToReview();
  ASSERT_EQ(second["phase"], "awaiting-commit") << second.dump();
  ASSERT_EQ(commit(2)["committed"].value("revision", 0), 2);
  const json stale = currentStatus(*client)["last_check"];
  EXPECT_EQ(stale.value("committed_revision", 0), 1) << stale.dump();
  EXPECT_EQ(stale.value("stale", false), true) << stale.dump();
  const std::string why = stale.value("stale_reason", "");
  EXPECT_NE(why.find("checked revision 1; revision 2 is committed"), std::string::npos) << why;
  const CliRun old = runCli("status --socket " + socket());
  std::printf("spancal status after revision 2:\n%s", old.output.c_str());
  EXPECT_NE(old.output.find("last check is STALE: it checked revision 1"), std::string::npos)
      << old.output;
}

}  // namespace
}  // namespace spancal::daemon
