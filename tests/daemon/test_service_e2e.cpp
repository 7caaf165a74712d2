// End to end: the service with real detection (calib/detect) and the real method-R pipeline,
// frames served from a rendered two-camera rod session (the paper's rig) (calib/sim), GPIO through
// the pipe backend, the operator's commands through the control socket. The committed extrinsics
// must match the rendered rig. Faults: a camera that stops delivering mid-session, a failing
// quality gate; in each the service keeps running and the committed file is unchanged.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include "calib/io/extrinsics_file.hpp"
#include "calib/io/result_record.hpp"
#include "calib/sim/rod_session.hpp"
#include "daemon/spancald/real_seams.hpp"
#include "rendered_rod_rig.hpp"
#include "service_harness.hpp"
#include "solution_fixture.hpp"
#include "support/temp_dir.hpp"

namespace spancal::daemon {
namespace {

using nlohmann::json;
using namespace spancal::testing;

TEST(ServiceEndToEnd, ScriptedSessionCommitsTheRenderedRig) {
  Rig rig;
  Running r = startService(rig, "max_rms_px = 0.5\nmin_views_per_camera = 3\n");
  ControlClient c(r.config.control.socket.string());
  ASSERT_TRUE(c.connected());
  // Wrong order first: confirm before start is refused, nothing changes.
  json a = request(c, R"({"cmd":"confirm"})");
  EXPECT_EQ(a["ok"], false);
  EXPECT_NE(a["message"].get<std::string>().find("start one first"), std::string::npos);
  a = request(c, R"({"cmd":"start"})");
  ASSERT_EQ(a["ok"], true) << a.dump();
  EXPECT_EQ(a["status"]["placements"], 3);
  runPlan(r, c);
  const json s = waitStatus(
      c, [](const json& j) { return j["phase"] == "idle"; }, 120);
  ASSERT_TRUE(s["committed"].is_object()) << s.dump();
  EXPECT_EQ(s["committed"]["revision"], 1) << s.dump();
  EXPECT_EQ(s["accepted_views"][rig.session.cameras[1].name], 3);
  // The panel after a commit: lamp_good lit (this rig wires lamp_good and lamp_bad).
  EXPECT_EQ(s["lamp"], "good") << s.dump();
  EXPECT_EQ(s["lamp_wired"], true) << s.dump();
  // Within tolerance of the rendered rig.
  const ExtrinsicsSolution got = readExtrinsicsJson(r.config.output.dir / kExtrinsicsJson);
  for (std::size_t k = 1; k < rig.truth.cameras.size(); ++k) {
    const CameraExtrinsics* e = nullptr;
    for (const auto& x : got.cameras)
      if (x.camera == rig.truth.cameras[k]) e = &x;
    ASSERT_NE(e, nullptr);
    const PoseDifference d = poseDifference(rig.truth.T_base_cam[k], e->T_base_cam);
    std::printf("%s: error %.4f mm, %.2f arcsec (1 sigma %.4f mm)\n", e->camera.c_str(),
                d.translation_mm, d.rotation_arcsec, e->sigma_translation_mm.norm());
    EXPECT_LT(d.translation_mm, 0.2) << e->camera;
    EXPECT_LT(d.rotation_arcsec, 10.0) << e->camera;
  }
  // The session is recorded in the session format and re-solvable.
  const std::string id = s["committed"]["session_id"];
  const Session rec = loadSession(r.config.sessions.dir / id);
  EXPECT_EQ(rec.placements.size(), 3u);
  EXPECT_TRUE(std::filesystem::exists(r.config.sessions.dir / id / "events.jsonl"));
  EXPECT_TRUE(std::filesystem::exists(r.config.sessions.dir / id / "result.json"));
  // The solve's result record next to it, of this session, with the committed extrinsics and the
  // service's gates: what `spancal report` reads instead of solving again.
  const ResultRecord record = readResultRecord(r.config.sessions.dir / id / kResultRecordFile);
  EXPECT_EQ(recordMismatch(record, rec), "");
  ASSERT_EQ(record.solution.cameras.size(), got.cameras.size());
  for (std::size_t k = 0; k < got.cameras.size(); ++k) {
    EXPECT_EQ(record.solution.cameras[k].camera, got.cameras[k].camera);
    EXPECT_LT(poseDifference(record.solution.cameras[k].T_base_cam, got.cameras[k].T_base_cam)
                  .translation_mm,
              1e-9);
    EXPECT_EQ(record.solution.cameras[k].points, got.cameras[k].points);
  }
  EXPECT_EQ(record.gates_source, "spancald [gates]");
  EXPECT_FALSE(record.gates.empty());
  for (const auto& g : record.gates) EXPECT_TRUE(g.pass) << g.gate << " " << g.subject;
  EXPECT_EQ(record.views.size(), 3u * rig.session.cameras.size());
  // History and export.
  EXPECT_EQ(request(c, R"({"cmd":"history"})")["history"].size(), 1u);
  const json k = request(c, R"({"cmd":"export","format":"kalibr"})");
  EXPECT_NE(k["content"].get<std::string>().find("T_cn_cnm1"), std::string::npos) << k.dump();
}

std::string readText(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Found disabled: after the lost camera came back, the next press was never acted on. The
// test's press came ~2 ms after its previous release, which the debouncer (10 ms) rightly
// merges into one contact bounce: the line never settled released, so no new press. The
// service was right; the script pressed faster than a person can. Running::press now waits for
// each edge to settle, as a person's hand does.
TEST(ServiceEndToEnd, CameraLostMidSessionAndFailingGateKeepTheCommittedFile) {
  Rig rig;
  SessionFrames* frames = nullptr;
  // A committed calibration to protect, then a gate no real calibration meets.
  Running r = startService(rig, "max_rms_px = 0.0001\nmin_views_per_camera = 3\n", &frames,
                           [](const DaemonConfig& c) {
                             CommitStore store({c.output.dir, c.output.mode, std::nullopt, 5});
                             ExtrinsicsSolution sol = testSolution(3);
                             sol.cameras.resize(2);
                             sol.cameras[0].camera = "cam1";
                             sol.cameras[1].camera = "cam2";
                             store.commit(spancal::testing::recordOf(sol, "earlier-session"));
                           });
  const std::string committed = readText(r.config.output.dir / kExtrinsicsJson);
  ASSERT_NE(committed.find("earlier-session"), std::string::npos);
  ControlClient c(r.config.control.socket.string());
  ASSERT_EQ(request(c, R"({"cmd":"start"})")["ok"], true);
  // First shot fine, then camera 2 (group B) is lost: the shot is rejected with the reason.
  r.press();
  waitStatus(c, [](const json& j) { return j["phase"] == "waiting-confirm" && j["shot"] == 2; });
  frames->lose(rig.session.cameras[1].name);
  const std::string before = currentStatus(c)["message"];
  r.press();
  json s = waitStatus(
      c, [&](const json& j) { return j["message"] != before && j["phase"] == "waiting-confirm"; });
  EXPECT_NE(s["message"].get<std::string>().find("rejected"), std::string::npos) << s.dump();
  EXPECT_NE(s["message"].get<std::string>().find("camera lost"), std::string::npos) << s.dump();
  EXPECT_EQ(s["shot"], 2);
  EXPECT_TRUE(s["unavailable_cameras"].contains(rig.session.cameras[1].name));
  // It comes back; the same shot is taken again, the session completes, the gate rejects it.
  frames->restore();
  runPlan(r, c);
  s = waitStatus(
      c, [](const json& j) { return j["phase"] == "idle"; }, 120);
  EXPECT_EQ(s["gates"]["pass"], false) << s.dump();
  EXPECT_NE(s["message"].get<std::string>().find("max_rms_px"), std::string::npos) << s.dump();
  EXPECT_EQ(s["accepted_views"][rig.session.cameras[1].name], 3) << s.dump();
  EXPECT_EQ(s["committed"]["session_id"], "earlier-session") << s.dump();
  EXPECT_EQ(readText(r.config.output.dir / kExtrinsicsJson), committed);
  EXPECT_EQ(request(c, R"({"cmd":"ping"})")["ok"], true);
}

}  // namespace
}  // namespace spancal::daemon
