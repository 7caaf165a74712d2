// Issue 19 item 1 through the real service on the rendered two-camera rod rig
// (rendered_rod_rig.hpp), [session] auto_commit = false:
// - a session whose solution.json is gone when `commit` comes, or was edited after the solve, is
//   refused, naming the file, and nothing is committed;
// - for one committed revision, every consumer gives its result record's numbers: status'
//   committed 1σ, history (the request and the client), the Kalibr and JSON exports,
//   extrinsics.json, `spancal compare`, the rig check's committed inputs (check.json) and
//   `spancal verify` — exactly where a figure is written to full precision, to the printed
//   digits where it is printed;
// - the same revision as an older spancald committed it (no solution.json): history says it
//   predates the record, the Kalibr export, `verify` and `compare` refuse it, the JSON export
//   gives the file with a note.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>

#include "calib/io/camera_model_file.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "cli/cli_run.hpp"
#include "daemon/common/revision_files.hpp"
#include "rendered_rod_rig.hpp"
#include "service_harness.hpp"

namespace spancal::daemon {
namespace {

using nlohmann::json;
using namespace spancal::testing;
namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

json cameraIn(const json& cameras, const std::string& name) {
  if (cameras.is_array())
    for (const auto& c : cameras)
      if (c.value("name", "") == name) return c;
  return json();
}

// The first match of `re` in `text`, its groups as numbers (empty when it does not match).
std::vector<double> numbers(const std::string& text, const std::string& re) {
  std::smatch m;
  std::vector<double> out;
  if (!std::regex_search(text, m, std::regex(re))) return out;
  for (std::size_t i = 1; i < m.size(); ++i) out.push_back(std::stod(m[i]));
  return out;
}

void expectPrinted(double printed, double exact, int decimals, const std::string& where) {
  EXPECT_NEAR(printed, exact, 0.5 * std::pow(10.0, -decimals) + 1e-12) << where;
}

template <int R, int C>
void expectRows(const json& rows, const Eigen::Matrix<double, R, C>& m, const std::string& what) {
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(R)) << what;
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) EXPECT_EQ(rows[r][c].get<double>(), m(r, c)) << what;
}

class ServiceCommittedResult : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string text = rig.configText("max_rms_px = 0.5\nmin_views_per_camera = 3\n") +
                       "auto_commit = false\n[check]\nplacements = 1\n";
    DaemonConfig config = parseConfig(text, rig.dir.path() / "spancald.toml");
    ServiceParts parts;
    parts.frames = std::make_unique<SessionFrames>(rig.session);
    parts.detector = std::make_unique<MethodDetector>(config);
    parts.solver = std::make_unique<MethodSolver>();
    running = std::make_unique<Running>(std::move(config), std::move(parts));
    client = std::make_unique<ControlClient>(running->config.control.socket.string());
    ASSERT_TRUE(client->connected());
  }

  std::string socket() const { return running->config.control.socket.string(); }

  json solveToReview() {
    const json a = request(*client, R"({"cmd":"start"})");
    EXPECT_EQ(a["ok"], true) << a.dump();
    runPlan(*running, *client);
    return waitStatus(
        *client, [](const json& j) { return j["phase"] != "solving" && j["phase"] != "capturing"; },
        120);
  }

  Rig rig;
  std::unique_ptr<Running> running;
  std::unique_ptr<ControlClient> client;
};

TEST_F(ServiceCommittedResult, EveryConsumerGivesTheRecordsNumbers) {
  const fs::path out = running->config.output.dir;
  // --- A record edited after the solve (its session's still, by id and fingerprint): refused.
  const json edited = solveToReview();
  ASSERT_EQ(edited["phase"], "awaiting-commit") << edited.dump();
  const fs::path file =
      running->config.sessions.dir / edited["session_id"].get<std::string>() / kResultRecordFile;
  json doc = json::parse(slurp(file));
  auto& t = doc["solution"]["cameras"][1]["T_base_cam"][0][3];
  t = t.get<double>() + 0.5;
  std::ofstream(file, std::ios::trunc) << doc.dump(1);
  request(*client, R"({"cmd":"commit"})");
  const json not_judged = waitStatus(
      *client, [](const json& j) { return j["phase"] == "idle"; }, 60);
  EXPECT_TRUE(not_judged["committed"].is_null()) << not_judged.dump();
  EXPECT_NE(not_judged.value("message", "").find("not the solution the quality gates judged"),
            std::string::npos)
      << not_judged.dump();

  // --- No record, no commit.
  const json first = solveToReview();
  ASSERT_EQ(first["phase"], "awaiting-commit") << first.dump();
  const fs::path lost =
      running->config.sessions.dir / first["session_id"].get<std::string>() / kResultRecordFile;
  ASSERT_TRUE(fs::exists(lost));
  fs::remove(lost);
  request(*client, R"({"cmd":"commit"})");
  const json refused = waitStatus(
      *client, [](const json& j) { return j["phase"] == "idle"; }, 60);
  EXPECT_TRUE(refused["committed"].is_null()) << refused.dump();
  const std::string msg = refused.value("message", "");
  EXPECT_NE(msg.find("commit refused (nothing committed): "), std::string::npos) << msg;
  EXPECT_NE(msg.find("no solution.json"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(out / kCurrentLink));

  // --- Committed: revision 1, read as every consumer reads it.
  ASSERT_EQ(solveToReview()["phase"], "awaiting-commit");
  request(*client, R"({"cmd":"commit"})");
  const json done = waitStatus(
      *client, [](const json& j) { return j["phase"] == "idle" && j["committed"].is_object(); },
      60);
  ASSERT_EQ(done["committed"].value("revision", 0), 1) << done.dump();
  const fs::path rev = resolveRevisionDir(out);
  const auto t0 = std::chrono::steady_clock::now();
  const ResultRecord rec = readCommittedResult(rev, 1).record;
  std::printf(
      "solution.json %zu bytes; readCommittedResult %.1f ms\n",
      static_cast<std::size_t>(fs::file_size(rev / kResultRecordFile)),
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  EXPECT_EQ(rec.session_id, done["committed"]["session_id"]);
  const std::string cam = rig.session.cameras[1].name;  // the non-base camera
  const CameraExtrinsics& rc = *rec.camera(cam);
  const CameraSigma sigma = cameraSigma(rc);
  const std::string source = intrinsicsSource(rc);
  std::printf("%s in the record: 1σ %.6f mm / %.4f arcsec, intrinsics %s\n", cam.c_str(),
              sigma.translation_mm, sigma.rotation_arcsec, source.c_str());

  // status' committed 1σ.
  const json st = cameraIn(done["committed"]["cameras"], cam);
  ASSERT_TRUE(st.is_object()) << done.dump();
  EXPECT_EQ(st["sigma_translation_mm"].get<double>(), sigma.translation_mm);
  EXPECT_EQ(st["sigma_rotation_arcsec"].get<double>(), sigma.rotation_arcsec);
  EXPECT_EQ(st["intrinsics"], source);

  // history, the request and the client's printout.
  const json h = request(*client, R"({"cmd":"history"})");
  ASSERT_EQ(h["ok"], true) << h.dump();
  ASSERT_EQ(h["history"].size(), 1u) << h.dump();
  const json& e = h["history"][0];
  EXPECT_EQ(e["record"], true);
  EXPECT_EQ(e["session_id"], rec.session_id);
  EXPECT_EQ(e["method"], rec.solution.method);
  EXPECT_EQ(e["solved"], rec.created);
  const json hc = cameraIn(e["cameras"], cam);
  EXPECT_EQ(hc["sigma_translation_mm"].get<double>(), sigma.translation_mm);
  EXPECT_EQ(hc["sigma_rotation_arcsec"].get<double>(), sigma.rotation_arcsec);
  EXPECT_EQ(hc["intrinsics"], source);
  const CliRun history = runCli("history --socket " + socket());
  ASSERT_EQ(history.exit_code, 0) << history.output;
  std::printf("spancal history:\n%s", history.output.c_str());
  const auto hp = numbers(
      history.output, "\n  " + cam + " 1σ ([0-9.]+) mm / ([0-9.]+)″, intrinsics " + source + "\n");
  ASSERT_EQ(hp.size(), 2u) << history.output;
  expectPrinted(hp[0], sigma.translation_mm, 4, "history printout, mm");
  expectPrinted(hp[1], sigma.rotation_arcsec, 2, "history printout, arcsec");
  EXPECT_NE(history.output.find("session " + rec.session_id), std::string::npos);

  // The Kalibr export: the record's intrinsics, to the last bit.
  const json k = request(*client, R"({"cmd":"export","format":"kalibr"})");
  ASSERT_EQ(k["ok"], true) << k.dump();
  const std::string kalibr = k["content"];
  const std::regex kre("intrinsics: \\[([^,]+), ([^,]+), ([^,]+), ([^\\]]+)\\]");
  std::size_t n = 0;
  for (auto it = std::sregex_iterator(kalibr.begin(), kalibr.end(), kre);
       it != std::sregex_iterator() && n < rec.solution.cameras.size(); ++it, ++n) {
    const CameraIntrinsics& K = rec.solution.cameras[n].intrinsics;
    EXPECT_EQ(std::stod((*it)[1]), K.fx);
    EXPECT_EQ(std::stod((*it)[2]), K.fy);
    EXPECT_EQ(std::stod((*it)[3]), K.cx);
    EXPECT_EQ(std::stod((*it)[4]), K.cy);
  }
  EXPECT_EQ(n, rec.solution.cameras.size()) << kalibr;

  // extrinsics.json (the JSON export is its bytes).
  const json x = request(*client, R"({"cmd":"export","format":"json"})");
  ASSERT_EQ(x["ok"], true) << x.dump();
  EXPECT_EQ(x["content"], slurp(rev / kExtrinsicsJson));
  const ExtrinsicsSolution ext = readExtrinsicsJson(rev / kExtrinsicsJson);
  ASSERT_EQ(ext.cameras.size(), rec.solution.cameras.size());
  for (std::size_t i = 0; i < ext.cameras.size(); ++i) {
    const CameraExtrinsics &a = ext.cameras[i], &b = rec.solution.cameras[i];
    EXPECT_EQ(a.T_base_cam.matrix(), b.T_base_cam.matrix()) << a.camera;
    EXPECT_EQ(a.covariance, b.covariance) << a.camera;
    EXPECT_EQ(a.intrinsics.linearArray(), b.intrinsics.linearArray()) << a.camera;
    EXPECT_EQ(a.intrinsics.dist.asArray(), b.intrinsics.dist.asArray()) << a.camera;
    EXPECT_EQ(a.intrinsics_refined, b.intrinsics_refined) << a.camera;
  }

  // `spancal compare` of the revision against the rendered truth.
  const CliRun compared =
      runCli("compare " + rig.session.dir.string() + " --revision " + out.string());
  EXPECT_EQ(compared.exit_code, 0) << compared.output;
  const auto cr = numbers(compared.output, "\n" + cam +
                                               " +([0-9.]+) +([0-9.]+) +([0-9.]+) +([0-9.]+) "
                                               "+([0-9.]+) +([0-9.]+)\n");
  ASSERT_EQ(cr.size(), 6u) << compared.output;
  expectPrinted(cr[1], sigma.translation_mm, 4, "compare, mm");
  expectPrinted(cr[4], sigma.rotation_arcsec, 2, "compare, arcsec");

  // The rig check: what it held of revision 1 is the record's.
  ASSERT_EQ(request(*client, R"({"cmd":"check"})")["ok"], true);
  runPlan(*running, *client);
  const json checked = waitStatus(
      *client, [](const json& j) { return j["phase"] == "idle" && j["last_check"].is_object(); },
      120);
  const json lc = checked["last_check"];
  EXPECT_EQ(lc.value("verdict", ""), "holds") << lc.dump();
  const json cj = json::parse(slurp(lc.value("record", "")));
  EXPECT_EQ(cj["committed_file"], (rev / kResultRecordFile).string());
  ASSERT_EQ(cj["committed_inputs"].size(), rec.solution.cameras.size()) << cj.dump();
  for (const auto& in : cj["committed_inputs"]) {
    const CameraExtrinsics& c = *rec.camera(in["name"]);
    expectRows(in["T_base_cam"], Eigen::Matrix4d(c.T_base_cam.matrix()), c.camera + " T");
    const auto lin = c.intrinsics.linearArray();
    const auto dist = c.intrinsics.dist.asArray();
    for (std::size_t i = 0; i < 10; ++i)
      EXPECT_EQ(in["intrinsics"][i].get<double>(), i < 5 ? lin[i] : dist[i - 5]) << c.camera;
    EXPECT_EQ(in["intrinsics_source"], intrinsicsSource(c));
    // The covariance given the intrinsics where the solve made one (every non-base camera).
    EXPECT_TRUE(c.has_covariance_given_intrinsics || c.camera == rec.solution.base_camera);
    expectRows(in["covariance"],
               c.has_covariance_given_intrinsics ? c.covariance_given_intrinsics : c.covariance,
               c.camera + " covariance");
  }
  const fs::path check_dir = running->config.sessions.dir / lc.value("session_id", "");
  const CliRun verified = runCli("verify " + check_dir.string() + " --against " + out.string());
  EXPECT_EQ(verified.exit_code, 0) << verified.output;
  EXPECT_NE(verified.output.find("(revision 1,"), std::string::npos) << verified.output;

  // --- The same revision as an older spancald wrote it: no solution.json.
  {
    std::istringstream lines(slurp(rev / kManifestFile));
    std::vector<std::pair<std::string, std::string>> files;
    for (std::string line; std::getline(lines, line);)
      if (line.substr(66) != kResultRecordFile)
        files.emplace_back(line.substr(66), slurp(rev / line.substr(66)));
    fs::remove(rev / kResultRecordFile);
    std::ofstream(rev / kManifestFile, std::ios::trunc) << manifestText(files);
  }
  const json old = request(*client, R"({"cmd":"history"})")["history"][0];
  EXPECT_EQ(old["record"], false) << old.dump();
  EXPECT_EQ(old["verified"], true) << old.dump();
  EXPECT_NE(old.value("note", "").find("revision 1 predates the result record"), std::string::npos)
      << old.dump();
  const json ok = request(*client, R"({"cmd":"export","format":"kalibr"})");
  EXPECT_EQ(ok["ok"], false) << ok.dump();
  EXPECT_NE(ok.value("error", "").find("export refused: "), std::string::npos) << ok.dump();
  const json oj = request(*client, R"({"cmd":"export","format":"json"})");
  EXPECT_EQ(oj["ok"], true) << oj.dump();
  EXPECT_NE(oj.value("note", "").find("predates the result record"), std::string::npos);
  const CliRun ov = runCli("verify " + check_dir.string() + " --against " + out.string());
  EXPECT_EQ(ov.exit_code, 1) << ov.output;
  EXPECT_NE(ov.output.find("verify refused: "), std::string::npos) << ov.output;
  EXPECT_NE(ov.output.find("predates the result record"), std::string::npos) << ov.output;
  const CliRun oc = runCli("compare " + rig.session.dir.string() + " --revision " + out.string());
  EXPECT_EQ(oc.exit_code, 1) << oc.output;
  EXPECT_NE(oc.output.find("compare refused: "), std::string::npos) << oc.output;
}

}  // namespace
}  // namespace spancal::daemon
