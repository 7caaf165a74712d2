// The check session end to end on the real acquisition path (docs/check.md), for both methods:
// three in-process Aravis fake cameras deliver rendered views (daemon/spancald/demo_rig.hpp). A
// calibration session is run and committed; then check sessions with placements rendered apart
// from the calibration's (their own attitudes and image noise; method L: one bar placement per
// camera pair): the unmoved rig holds; with one camera's true pose moved by 0.1 mm / 20″ after
// the commit, the check fails naming that camera. The committed extrinsics never change.
#include <cstdio>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "calib/io/extrinsics_file.hpp"
#include "daemon/common/check_run.hpp"
#include "daemon/spancald/demo_rig.hpp"
#include "daemon/spancald/real_seams.hpp"
#include "service_harness.hpp"
#include "support/temp_dir.hpp"

namespace spancal::daemon {
namespace {

using namespace spancal::testing;

std::string readAll(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

ServiceParts partsFor(DemoRig& rig, const DaemonConfig& config) {
  ServiceParts parts;
  std::vector<std::string> names;
  for (const auto& c : config.cameras) names.push_back(c.name);
  parts.frames = std::make_unique<RigFrameSource>(rig.rigConfig(config), names,
                                                  std::chrono::milliseconds(5000), rig.openers());
  parts.detector = makeDetector(config);
  parts.solver = makeSolver(config);
  return parts;
}

// The last level the service gave an output role (false if never set).
bool lampLevel(const Running& r, const std::string& role) {
  int index = -1;
  for (std::size_t i = 0; i < r.config.gpio.outputs.size(); ++i)
    if (r.config.gpio.outputs[i].role == role) index = static_cast<int>(i);
  bool level = false;
  for (const auto& c : r.pipe->output_history())
    if (c.output == index) level = c.level;
  return level;
}

class ServiceCheck : public ::testing::TestWithParam<Method> {
 protected:
  bool lineMethod() const { return GetParam() == Method::L; }
  // Placements of a check session: method L places the bar once per camera pair.
  int checkPlacements() const { return lineMethod() ? 2 : 1; }

  void SetUp() override {
    DemoRigOptions o;
    o.method = GetParam();
    o.cameras = 3;
    o.placements = lineMethod() ? 8 : 3;
    o.check_placements = 1;
    o.seed = 3;
    if (lineMethod()) o.blur_sigma_px = 0.7, o.noise_sigma = 1.0;
    rig = std::make_unique<DemoRig>(dir.path(), o);
    config = parseConfig(
        rig->configText(dir.path(), "[gates]\nmin_views_per_camera = 3\n[check]\nplacements = 1\n"),
        dir.path() / "spancald.toml");
    ASSERT_EQ(config.check.placements, 1);
    // Calibrate and commit.
    Running r(config, partsFor(*rig, config));
    ControlClient c(r.config.control.socket.string());
    ASSERT_TRUE(c.connected());
    // Nothing committed yet: a check is refused with the reason, and no session is started.
    const json refused = request(c, R"({"cmd":"check"})");
    ASSERT_TRUE(refused.is_object()) << "no answer to check: " << refused;
    EXPECT_EQ(refused.value("ok", true), false) << refused.dump();
    EXPECT_NE(refused.value("message", "").find("nothing is committed"), std::string::npos)
        << refused.dump();
    const json started = request(c, R"({"cmd":"start"})");
    ASSERT_TRUE(started.is_object() && started.value("ok", false))
        << "the calibration did not start: " << started;
    runPlan(r, c, [&](const json& s) {
      rig->show(s["placement"].get<int>() - 1, s["group"].get<std::string>());
    });
    const json s = waitStatus(
        c, [](const json& j) { return j["phase"] == "idle"; }, 120);
    ASSERT_TRUE(s.is_object() && s.contains("committed") && s["committed"].is_object())
        << "the calibration session ended without a committed revision; last status " << s;
    committed_json = readAll(config.output.dir / kExtrinsicsJson);
    committed_yaml = readAll(config.output.dir / kExtrinsicsYaml);
    revision = s["committed"].value("revision", -1);
    ASSERT_GT(revision, 0) << "committed without a revision number: " << s;
    // The committed file carries each camera's own residual scale for the fit test.
    const ExtrinsicsSolution e = readExtrinsicsJson(config.output.dir / kExtrinsicsJson);
    for (const auto& cam : e.cameras) EXPECT_GT(cam.residual_dof, 0) << cam.camera;
  }

  // Runs a check session (started by `how`: "client" or the GPIO "check" input) showing the
  // check placements; returns the final status.
  json runCheck(const std::string& how) {
    Running r(config, partsFor(*rig, config));
    ControlClient c(r.config.control.socket.string());
    EXPECT_TRUE(c.connected());
    if (how == "client") {
      const json a = request(c, R"({"cmd":"check"})");
      EXPECT_EQ(a["ok"], true) << a.dump();
    } else {
      r.press("check");
    }
    const json started = waitStatus(c, [](const json& j) { return j["phase"] != "idle"; });
    EXPECT_EQ(started["session_kind"], "check") << started.dump();
    EXPECT_EQ(started["placements"], checkPlacements()) << started.dump();
    // A check never commits: refused while it runs.
    const json commit = request(c, R"({"cmd":"commit"})");
    EXPECT_EQ(commit["ok"], false) << commit.dump();
    runPlan(r, c, [&](const json& st) {
      rig->showCheck(st["placement"].get<int>() - 1, st["group"].get<std::string>());
    });
    const json s = waitStatus(
        c, [](const json& j) { return j["phase"] == "idle" && j["last_check"].is_object(); }, 120);
    good_lamp = lampLevel(r, "lamp_good");
    bad_lamp = lampLevel(r, "lamp_bad");
    // Nothing committed: the files are byte for byte those of the calibration.
    EXPECT_EQ(readAll(config.output.dir / kExtrinsicsJson), committed_json);
    EXPECT_EQ(readAll(config.output.dir / kExtrinsicsYaml), committed_yaml);
    EXPECT_EQ(s["committed"]["revision"], revision);
    return s;
  }

  // check.json of the session the status names.
  json record(const json& status) const {
    const auto file =
        config.sessions.dir / status["last_check"]["session_id"].get<std::string>() / "check.json";
    return json::parse(readAll(file));
  }

  TempDir dir;
  std::unique_ptr<DemoRig> rig;
  DaemonConfig config;
  std::string committed_json, committed_yaml;
  int revision = 0;
  bool good_lamp = false, bad_lamp = false;
};

TEST_P(ServiceCheck, UnmovedRigHolds) {
  const json s = runCheck("client");
  const json& last = s["last_check"];
  EXPECT_EQ(last["verdict"], "holds") << last.dump(2);
  for (const auto& cam : last["cameras"])  // the figures docs/check.md quotes
    std::printf("%s\n", cam["message"].get<std::string>().c_str());
  EXPECT_NE(last["summary"].get<std::string>().find("calibration holds"), std::string::npos)
      << last.dump();
  EXPECT_EQ(last["committed_revision"], revision);
  ASSERT_EQ(last["cameras"].size(), 3u);
  for (const auto& cam : last["cameras"]) {
    EXPECT_EQ(cam["verdict"], "holds") << cam.dump();
    if (cam.contains("mahalanobis")) {
      EXPECT_LT(cam["mahalanobis"].get<double>(), cam["mahalanobis_limit"].get<double>());
      // The check's estimate agrees with the committed one to the calibration's accuracy
      // (method L: to the check's, below).
      if (!lineMethod()) {
        EXPECT_LT(cam["translation_mm"].get<double>(), 0.1) << cam.dump();
      }
    }
  }
  EXPECT_TRUE(good_lamp);
  EXPECT_FALSE(bad_lamp);
  // The record: check.json with the numbers, the report page, result.json with the outcome.
  const json rec = record(s);
  EXPECT_EQ(rec["format"], "spancal-check");
  EXPECT_EQ(rec["verdict"], "holds");
  EXPECT_EQ(rec["placements"], checkPlacements());
  EXPECT_EQ(rec["method"], methodName(GetParam()));
  for (const auto& cam : rec["cameras"]) {
    EXPECT_EQ(cam["fit_tested"], true) << cam.dump();
    // One bar placement per pair determines 5 of a camera's 6 directions, some weakly: the
    // change found is within a few of its own 1σ, not within the calibration's.
    if (cam.contains("change_dof")) {
      EXPECT_EQ(cam["change_dof"], lineMethod() ? 5 : 6) << cam.dump();
      EXPECT_LT(cam["translation_mm"].get<double>(), 4 * cam["sigma_translation_mm"].get<double>())
          << cam.dump();
    }
  }
  const auto session_dir = config.sessions.dir / last["session_id"].get<std::string>();
  const std::string html = readAll(session_dir / "check.html");
  EXPECT_NE(html.find("data-key=\"verdict\">holds"), std::string::npos);
  EXPECT_TRUE(waitFor([&] { return std::filesystem::exists(session_dir / "result.json"); },
                      std::chrono::seconds(5)));
  const json result = json::parse(readAll(session_dir / "result.json"));
  EXPECT_EQ(result["outcome"], "holds") << result.dump();

  // A restart keeps the answer, marked as from before it.
  {
    Running again(config, partsFor(*rig, config));
    ControlClient c(again.config.control.socket.string());
    ASSERT_TRUE(c.connected());
    const json st = currentStatus(c);
    const json& kept = st["last_check"];
    ASSERT_TRUE(kept.is_object()) << st.dump();
    EXPECT_EQ(kept["before_restart"], true) << kept.dump();
    EXPECT_NE(kept["note"].get<std::string>().find("before the service restarted"),
              std::string::npos);
    EXPECT_EQ(kept["session_id"], last["session_id"]);
    EXPECT_EQ(kept["verdict"], "holds");
    EXPECT_EQ(kept["cameras"], last["cameras"]);
  }
  // A file that is not a check's answer is ignored (logged), the service starts.
  {
    std::ofstream(config.sessions.dir / kLastCheckFile) << "\xff\xfe not json";
    Running again(config, partsFor(*rig, config));
    ControlClient c(again.config.control.socket.string());
    ASSERT_TRUE(c.connected());
    EXPECT_TRUE(currentStatus(c)["last_check"].is_null());
  }
}

TEST_P(ServiceCheck, CameraMovedAfterTheCommitIsNamed) {
  // cam3 bumped after the calibration: 20″ about base x and 0.1 mm along base x.
  const int moved = 2;
  const std::string name = config.cameras[moved].name;
  rig->moveCamera(moved, Eigen::Vector3d(20.0 / kRadToArcsec, 0, 0), Eigen::Vector3d(0.1, 0, 0));
  const json s = runCheck("gpio");
  const json& last = s["last_check"];
  EXPECT_EQ(last["verdict"], "moved") << last.dump(2);
  for (const auto& cam : last["cameras"])  // the figures docs/check.md quotes
    std::printf("%s\n", cam["message"].get<std::string>().c_str());
  EXPECT_NE(last["summary"].get<std::string>().find(name + " moved"), std::string::npos)
      << last.dump();
  EXPECT_NE(last["summary"].get<std::string>().find("recalibrate"), std::string::npos);
  for (const auto& cam : last["cameras"]) {
    if (cam["name"] == name) {
      EXPECT_EQ(cam["verdict"], "moved") << cam.dump();
      EXPECT_GT(cam["mahalanobis"].get<double>(), cam["mahalanobis_limit"].get<double>());
      // The change found is the movement (0.1 mm, 20″) within a few of its 1σ (asserted on
      // the record below, which states the 1σ). One bar placement leaves the rotation about
      // the bar undetermined: the change in the other 5.
      if (lineMethod()) {
        EXPECT_EQ(cam["change_dof"], 5) << cam.dump();
      } else {
        EXPECT_NEAR(cam["rotation_arcsec"].get<double>(), 20, 6) << cam.dump();
      }
    } else {
      EXPECT_NE(cam["verdict"], "moved") << cam.dump();
    }
  }
  EXPECT_TRUE(bad_lamp);
  EXPECT_FALSE(good_lamp);
  const json rec = record(s);
  EXPECT_EQ(rec["verdict"], "moved");
  // The size of the change the record reports is the movement applied, within a few of the 1σ
  // it states along the change (3σ: the seed is fixed, one draw), for both methods.
  for (const auto& cam : rec["cameras"]) {
    if (cam["name"] != name) continue;
    ASSERT_TRUE(cam.contains("sigma_translation_mm")) << cam.dump();
    EXPECT_NEAR(cam["translation_mm"].get<double>(), 0.1,
                3 * cam["sigma_translation_mm"].get<double>())
        << cam.dump();
    EXPECT_NEAR(cam["rotation_arcsec"].get<double>(), 20.0,
                3 * cam["sigma_rotation_arcsec"].get<double>())
        << cam.dump();
  }
  // The status the client prints names the camera too.
  EXPECT_NE(s["message"].get<std::string>().find(name + " moved"), std::string::npos)
      << s["message"];
}

INSTANTIATE_TEST_SUITE_P(Methods, ServiceCheck, ::testing::Values(Method::R, Method::L),
                         [](const auto& method) { return methodName(method.param); });

}  // namespace
}  // namespace spancal::daemon
