// End to end on the real acquisition path: three in-process Aravis fake cameras
// (acquire/fake_camera.hpp) deliver their rendered views through CameraRig and RigFrameSource,
// triggered in software, as the rendered rig would be seen (daemon/spancald/demo_rig.hpp).
// A session scripted through the control socket (start) and the pipe GPIO backend (foot
// switch), real detection, the method's real pipeline: the committed extrinsics must be within
// tolerance of the rendered rig, and the recorded session must re-solve offline to the same.
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "calib/io/extrinsics_file.hpp"
#include "calib/io/intrinsics_file.hpp"
#include "calib/io/result_record.hpp"
#include "calib/pipeline/line_pipeline.hpp"
#include "calib/pipeline/rod_pipeline.hpp"
#include "daemon/spancald/demo_rig.hpp"
#include "daemon/spancald/real_seams.hpp"
#include "service_harness.hpp"
#include "support/sigma_check.hpp"
#include "support/temp_dir.hpp"

namespace spancal::daemon {
namespace {

using namespace spancal::testing;

struct Result {
  ExtrinsicsSolution committed;
  Session recorded;
};

// Runs a whole session on the fakes; the fakes show, for each prompt, the placement and group
// the service asks for (the operator put the target there).
// `hints`, when given, collects the guidance's coverage hints of every status the plan saw.
// `free_prompts`, when given, collects the prompt of every free view (issue 24) the plan asked for.
Result runSession(DemoRig& rig, const TempDir& dir, const std::string& extra,
                  std::vector<std::string>* hints = nullptr,
                  std::vector<std::string>* free_prompts = nullptr) {
  const DaemonConfig config =
      parseConfig(rig.configText(dir.path(), extra), dir.path() / "spancald.toml");
  ServiceParts parts;
  std::vector<std::string> names;
  for (const auto& c : config.cameras) names.push_back(c.name);
  parts.frames = std::make_unique<RigFrameSource>(rig.rigConfig(config), names,
                                                  std::chrono::milliseconds(5000), rig.openers());
  parts.detector = makeDetector(config);
  parts.solver = makeSolver(config);
  Running r(config, std::move(parts));
  ControlClient c(r.config.control.socket.string());
  EXPECT_TRUE(c.connected());
  const json a = request(c, R"({"cmd":"start"})");
  EXPECT_EQ(a["ok"], true) << a.dump();
  const int confirms = runPlan(r, c, [&](const json& s) {
    if (hints && s.contains("guidance"))
      for (const auto& h : s["guidance"]["coverage_hints"]) hints->push_back(h);
    if (free_prompts && s["free_view"].get<int>() > 0) free_prompts->push_back(s["prompt"]);
    rig.show(s["placement"].get<int>() - 1, s["group"].get<std::string>());
  });
  const json s = waitStatus(
      c, [](const json& j) { return j["phase"] == "idle"; }, 120);
  EXPECT_TRUE(s["committed"].is_object()) << s.dump();
  int shots = 0;
  for (const auto& p : config.plan) shots += static_cast<int>(p.shots.size());
  EXPECT_EQ(confirms, shots) << "every shot accepted at the first try";
  Result out;
  if (!s["committed"].is_object()) return out;
  out.committed = readExtrinsicsJson(config.output.dir / kExtrinsicsJson);
  out.recorded = loadSession(config.sessions.dir / s["committed"]["session_id"].get<std::string>());
  return out;
}

// Every non-base camera within 5σ of its own 1σ of the rendered rig, that 1σ within the band
// `limits` states (tests/support/sigma_check.hpp).
void expectWithinSigma(const GroundTruth& truth, const ExtrinsicsSolution& got,
                       const SigmaLimits& limits) {
  ASSERT_EQ(got.cameras.size(), truth.cameras.size());
  for (std::size_t k = 1; k < truth.cameras.size(); ++k) {
    const CameraExtrinsics* e = nullptr;
    for (const auto& x : got.cameras)
      if (x.camera == truth.cameras[k]) e = &x;
    ASSERT_NE(e, nullptr) << truth.cameras[k];
    EXPECT_EQ(errorBeyondSigma(truth.T_base_cam[k], *e, limits), "");
  }
}

TEST(ServiceFakeCameras, MethodRThreeCamerasAlongALongerRod) {
  TempDir dir;
  DemoRigOptions o;
  o.method = Method::R;
  o.cameras = 3;  // groups A, B, C: a 4680 mm rod
  o.placements = 3;
  o.seed = 3;
  DemoRig rig(dir.path(), o);
  ASSERT_EQ(rig.session().rod.groups.size(), 3u);
  EXPECT_DOUBLE_EQ(rig.session().rod.groups[2].offset_mm, 4680);
  std::vector<std::string> hints;
  const Result r = runSession(rig, dir, "[gates]\nmin_views_per_camera = 3\n", &hints);
  // 1σ measured on this rig 0.0135 / 0.0224 mm, 1.90 / 1.85″ (cam2 / cam3); band ×3 either way.
  expectWithinSigma(rig.truth(), r.committed, {5, 0.005, 0.06, 0.6, 6});
  // Intrinsics held as given: no call for the turn about the rod.
  for (const auto& h : hints) EXPECT_EQ(h.find("about the rod"), std::string::npos) << h;
  // The record re-solves offline (what `spancal solve` does: every image read and detected
  // again) to the committed calibration, to what the file's digits hold: the service solved
  // from the detections it made shot by shot, and they are the ones the images on disk give (a
  // centre 1e-6 px off would move a camera by ~1e-8 mm).
  const RodPipelineResult offline = solveRodSession(r.recorded);
  for (std::size_t k = 0; k < r.committed.cameras.size(); ++k) {
    const PoseDifference d = poseDifference(r.committed.cameras[k].T_base_cam,
                                            offline.joint.extrinsics.cameras[k].T_base_cam);
    EXPECT_LT(d.translation_mm, 1e-10) << k;
    EXPECT_LT(d.rotation_arcsec, 1e-8) << k;
  }
  const ResultRecord record = readResultRecord(r.recorded.dir / kResultRecordFile);
  ASSERT_EQ(record.views.size(), offline.detections.size());
  for (std::size_t i = 0; i < record.views.size(); ++i) {
    const RecordView& v = record.views[i];
    const DetectedView& d = offline.detections[i];
    EXPECT_EQ(v.camera, d.camera);
    EXPECT_EQ(v.found, d.detection.found) << v.camera << " " << v.placement;
    EXPECT_EQ(v.circles, static_cast<int>(d.detection.circles.size()));
    for (const auto& p : v.points)
      for (const auto& c : d.detection.circles) {
        if (c.id != p.id) continue;
        EXPECT_EQ(p.observed_px, c.centre_px) << v.camera << " circle " << c.id;
      }
  }
  // The service wrote the session's report (written off the service thread; the service's
  // shutdown at the end of runSession finishes its queued work): the gates passed, and the
  // first commit has nothing to be compared with.
  std::ifstream in(r.recorded.dir / "report.html");
  ASSERT_TRUE(in.good()) << (r.recorded.dir / "report.html");
  const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(html.find("data-key=\"verdict\">PASS"), std::string::npos);
  EXPECT_NE(html.find("spancald [gates]"), std::string::npos);
  EXPECT_NE(html.find("data-key=\"diff.none\""), std::string::npos);
}

// The stated tolerances on the daemon's path: one camera's intrinsics file carries a
// covariance (as `spancal intrinsics` writes it), [tolerances] states the other's 1σ and the
// rod's and plate's. The daemon's solve refines every camera's intrinsics with that prior, the
// committed extrinsics carry the refined intrinsics and an error budget with every part, and
// the recorded session states the same tolerances, so `spancal solve` re-solves it to the same.
TEST(ServiceFakeCameras, MethodRWithStatedTolerancesRefinesTheIntrinsicsWithTheirPriors) {
  TempDir dir;
  DemoRigOptions o;
  o.method = Method::R;
  o.cameras = 2;
  o.placements = 3;
  o.seed = 5;
  DemoRig rig(dir.path(), o);
  const SessionCamera& cam2 = rig.session().cameras[1];
  IntrinsicsCovariance cov = IntrinsicsCovariance::Zero();
  const double sigma[10] = {0.4, 0.4, 0.3, 0.3, 0, 0.001, 0, 0.0002, 0.0002, 0};
  for (int i = 0; i < 10; ++i) cov(i, i) = sigma[i] * sigma[i];
  saveIntrinsics(rig.session().dir / cam2.intrinsics_file, cam2.intrinsics, cov);
  std::vector<std::string> hints;
  const Result r = runSession(rig, dir,
                              "[gates]\nmin_views_per_camera = 3\n[tolerances]\n"
                              "intrinsics_sigma = { fx = 0.3, fy = 0.3, cx = 0.3, cy = 0.3 }\n"
                              "rod_offset_sigma_mm = 0.02\nplate_scale_sigma = 1e-4\n",
                              &hints);
  // 1σ measured on this rig 0.0633 mm, 7.01″ (intrinsics priors dominate); band ×3 either way.
  expectWithinSigma(rig.truth(), r.committed, {5, 0.02, 0.2, 2, 21});
  // The intrinsics are refined: after the first placement the guidance asks for the turn.
  bool roll_hint = false;
  for (const auto& h : hints)
    roll_hint =
        roll_hint || h.find("turn the plate about the rod by about ±15°") != std::string::npos;
  EXPECT_TRUE(roll_hint) << "no call for the roll about the rod in " << hints.size() << " hints";
  ASSERT_EQ(r.recorded.cameras.size(), 2u);
  ASSERT_TRUE(r.recorded.cameras[1].intrinsics_covariance.has_value());
  EXPECT_TRUE(r.recorded.cameras[1].intrinsics_covariance->isApprox(cov, 1e-9));
  EXPECT_FALSE(r.recorded.cameras[0].intrinsics_covariance.has_value());
  EXPECT_DOUBLE_EQ(r.recorded.tolerances.intrinsics_sigma[0], 0.3);
  EXPECT_DOUBLE_EQ(r.recorded.tolerances.rod_offset_sigma_mm, 0.02);
  // What the daemon committed: both cameras' intrinsics refined, cam2's k1 and p1 (stated only
  // in its file) among them; cam2's budget with an intrinsics, a rod and a target part.
  nlohmann::json j;
  std::ifstream committed(dir.path() / "extrinsics" / kExtrinsicsJson);
  ASSERT_TRUE(committed.good());
  committed >> j;
  ASSERT_EQ(j["cameras"].size(), 2u);
  for (const auto& c : j["cameras"]) EXPECT_TRUE(c.contains("refined_intrinsics")) << c.dump();
  const auto& c2 = j["cameras"][1];
  ASSERT_TRUE(c2.contains("error_budget")) << c2.dump();
  for (const char* part : {"detection_noise", "intrinsics", "rod", "target"})
    EXPECT_GT(c2["error_budget"][part]["translation_mm"].get<double>(), 0) << part;
  const auto& cov2 = c2["refined_intrinsics"]["covariance"];
  EXPECT_GT(cov2[5][5].get<double>(), 0) << "k1 of cam2 refined from its file's covariance";
  EXPECT_LT(cov2[5][5].get<double>(), 1.0001 * 0.001 * 0.001);
  EXPECT_EQ(j["cameras"][0]["refined_intrinsics"]["covariance"][5][5].get<double>(), 0)
      << "cam1's k1 has no stated 1σ: held";
  // Offline, from the record: the same solution.
  const RodPipelineResult offline = solveRodSession(r.recorded);
  for (std::size_t k = 0; k < r.committed.cameras.size(); ++k) {
    const PoseDifference d = poseDifference(r.committed.cameras[k].T_base_cam,
                                            offline.joint.extrinsics.cameras[k].T_base_cam);
    EXPECT_LT(d.translation_mm, 1e-6) << k;
  }
}

// Issue 24: a plan with free views per camera ([plan] free_views), captured by the foot switch
// like the placements (only the named camera sees the target), each prompt the guidance's, the
// session solved from the live detections with its free views handed to the solve, committed,
// and recorded in session.json's free_views.
TEST(ServiceFakeCameras, MethodRWithFreeViewsPerCamera) {
  TempDir dir;
  DemoRigOptions o;
  o.method = Method::R;
  o.cameras = 2;
  o.placements = 3;
  o.seed = 5;
  o.free_views_per_camera = 6;
  DemoRig rig(dir.path(), o);
  ASSERT_EQ(rig.freeViews().size(), 12u);
  const std::string config_text = rig.configText(dir.path());
  EXPECT_NE(config_text.find("[plan.free_views]"), std::string::npos) << config_text;
  std::vector<std::string> prompts;
  const Result r = runSession(rig, dir, "[gates]\nmin_views_per_camera = 3\n", nullptr, &prompts);
  ASSERT_EQ(r.recorded.cameras.size(), 2u);
  // Every free view was asked for with the guidance: where, which tilt, how near.
  ASSERT_EQ(prompts.size(), 12u);
  EXPECT_NE(prompts[0].find("free view 1 of 6 of cam1"), std::string::npos) << prompts[0];
  EXPECT_NE(prompts[0].find("top-left corner"), std::string::npos) << prompts[0];
  EXPECT_NE(prompts[0].find("tilted 30-45°"), std::string::npos) << prompts[0];
  EXPECT_NE(prompts[6].find("free view 1 of 6 of cam2"), std::string::npos) << prompts[6];
  EXPECT_NE(prompts[4].find("middle of the image's top edge"), std::string::npos) << prompts[4];
  // session.json lists them in plan order, each image of its camera's size.
  ASSERT_EQ(r.recorded.free_views.size(), 12u);
  for (std::size_t k = 0; k < 12; ++k) {
    const SessionFreeView& f = r.recorded.free_views[k];
    EXPECT_EQ(f.camera, k < 6 ? "cam1" : "cam2") << k;
    EXPECT_EQ(loadViewImage(r.recorded, f.camera, f.image).cols,
              r.recorded.camera(f.camera).intrinsics.width);
  }
  // The solve received them: the result record counts each camera's, every one found.
  const ResultRecord record = readResultRecord(r.recorded.dir / kResultRecordFile);
  ASSERT_EQ(record.inputs.size(), 2u);
  EXPECT_EQ(record.inputs[0].free_views, 6);
  EXPECT_EQ(record.inputs[1].free_views, 6);
  ASSERT_EQ(record.free_views.size(), 12u);
  for (const auto& f : record.free_views) EXPECT_TRUE(f.found) << f.image << ": " << f.reason;
  // The free views do not count as placement views (3 placements: 3 views per camera).
  int placement_views = 0;
  for (const auto& v : record.views) placement_views += v.camera == "cam1";
  EXPECT_EQ(placement_views, 3);
  // Offline, the recorded session detects the same free views and re-solves to the same.
  const RodPipelineResult offline = solveRodSession(r.recorded);
  EXPECT_EQ(offline.input.free_views.size(), 12u);
  for (std::size_t k = 0; k < r.committed.cameras.size(); ++k) {
    const PoseDifference d = poseDifference(r.committed.cameras[k].T_base_cam,
                                            offline.joint.extrinsics.cameras[k].T_base_cam);
    EXPECT_LT(d.translation_mm, 1e-10) << k;
  }
  expectWithinSigma(rig.truth(), r.committed, {5, 0.003, 0.2, 0.3, 20});
}

// Method L with three cameras: the bar is placed freely where the base camera and one other
// see it (pairs in turn), and the joint adjustment solves every camera at once.
TEST(ServiceFakeCameras, MethodLThreeCamerasInPairs) {
  TempDir dir;
  DemoRigOptions o;
  o.method = Method::L;
  o.cameras = 3;
  o.placements = 8;
  o.seed = 2;
  o.blur_sigma_px = 0.7;
  o.noise_sigma = 1.0;
  DemoRig rig(dir.path(), o);
  const Result r = runSession(rig, dir, "[gates]\nmin_views_per_camera = 3\n");
  // 1σ measured on this rig 0.0398 / 0.0298 mm, 7.73 / 5.73″ (cam2 / cam3); band ×3 either way.
  expectWithinSigma(rig.truth(), r.committed, {5, 0.01, 0.12, 2, 23});
  EXPECT_EQ(r.committed.method.rfind("L", 0), 0u) << r.committed.method;
  // The record is a method-L session that re-solves offline to the committed calibration.
  ASSERT_EQ(r.recorded.method, Method::L);
  EXPECT_EQ(r.recorded.placements.size(), 8u);
  EXPECT_EQ(r.recorded.bar.camera_ranges.size(), 3u);
  // (Without calib/line's leave-one-out, which throws for three cameras in pairs: `spancal
  // solve --no-leave-one-out`; the daemon runs calib/line's, which leaves out only what it can.)
  LinePipelineOptions po;
  po.leave_one_out = false;
  const LinePipelineResult offline = solveLineSession(r.recorded, po);
  for (std::size_t k = 0; k < r.committed.cameras.size(); ++k) {
    const PoseDifference d = poseDifference(r.committed.cameras[k].T_base_cam,
                                            offline.report.adjusted.cameras[k].T_base_cam);
    EXPECT_LT(d.translation_mm, 1e-6) << k;
  }
}

// Faults on the real path: the target not where the camera looks (the shot is rejected with
// the detector's reason and taken again), a double confirm (refused, nothing changes), abort.
TEST(ServiceFakeCameras, TargetNotVisibleAndDoubleConfirmAreRefusedWithTheReason) {
  TempDir dir;
  DemoRigOptions o;
  o.cameras = 3;
  o.placements = 1;
  o.seed = 3;
  DemoRig rig(dir.path(), o);
  std::string text = rig.configText(dir.path());
  text.replace(text.find("confirm_holdoff_ms = 50"), 23, "confirm_holdoff_ms = 300");
  const DaemonConfig config = parseConfig(text, dir.path() / "spancald.toml");
  std::vector<std::string> names;
  for (const auto& c : config.cameras) names.push_back(c.name);
  ServiceParts parts;
  parts.frames = std::make_unique<RigFrameSource>(rig.rigConfig(config), names,
                                                  std::chrono::milliseconds(5000), rig.openers());
  parts.detector = makeDetector(config);
  parts.solver = makeSolver(config);
  Running r(config, std::move(parts));
  ControlClient c(r.config.control.socket.string());
  ASSERT_EQ(request(c, R"({"cmd":"start"})")["ok"], true);

  // Nothing in view: rejected, the reason is the detector's, the same shot is asked again.
  rig.showNothing();
  std::string before = currentStatus(c)["message"];
  r.press();
  json s = waitStatus(
      c, [&](const json& j) { return j["phase"] == "waiting-confirm" && j["message"] != before; });
  // The detector's reason as it words it, once (it was "target not found: target absent: …").
  EXPECT_NE(s["message"].get<std::string>().find("rejected: cam1: target absent: "),
            std::string::npos)
      << s.dump();
  EXPECT_EQ(s["message"].get<std::string>().find("target not found"), std::string::npos)
      << s.dump();
  EXPECT_EQ(s["shot"], 1);
  EXPECT_EQ(s["accepted_views"]["cam1"], 0);

  // In view now; two confirms in one write: the first captures, the second is refused.
  rig.show(0, "A");
  std::this_thread::sleep_for(std::chrono::milliseconds(400));  // past the hold-off
  ASSERT_TRUE(c.send("{\"cmd\":\"confirm\"}\n{\"cmd\":\"confirm\"}\n"));
  const json first = json::parse(c.line(10000).value_or("{}"));
  const json second = json::parse(c.line(10000).value_or("{}"));
  EXPECT_EQ(first["ok"], true) << first.dump();
  EXPECT_EQ(second["ok"], false) << second.dump();
  EXPECT_NE(second["message"].get<std::string>().find("ignored"), std::string::npos)
      << second.dump();
  s = waitStatus(c, [](const json& j) { return j["shot"] == 2; });
  EXPECT_EQ(s["accepted_views"]["cam1"], 1) << s.dump();

  // Abort: nothing committed, the record says why it ended.
  const json ab = request(c, R"({"cmd":"abort"})");
  EXPECT_EQ(ab["ok"], true) << ab.dump();
  EXPECT_EQ(ab["status"]["phase"], "idle");
  EXPECT_FALSE(std::filesystem::exists(r.config.output.dir / kExtrinsicsJson));
  const std::string id = ab["status"]["session_id"];
  EXPECT_TRUE(
      waitFor([&] { return std::filesystem::exists(r.config.sessions.dir / id / "result.json"); },
              std::chrono::seconds(5)));
}

// Guidance on the real path: the target seated again where it was in the first placement is
// rejected as too close to it, with the reason in the status; moved, it is accepted; the status
// carries the coverage hints of the accepted shots.
TEST(ServiceFakeCameras, PlacementRepeatedAtTheSamePoseIsRejectedAsTooClose) {
  TempDir dir;
  DemoRigOptions o;
  o.cameras = 3;
  o.placements = 2;
  o.seed = 5;
  DemoRig rig(dir.path(), o);
  const DaemonConfig config = parseConfig(rig.configText(dir.path()), dir.path() / "spancald.toml");
  std::vector<std::string> names;
  for (const auto& cam : config.cameras) names.push_back(cam.name);
  ServiceParts parts;
  parts.frames = std::make_unique<RigFrameSource>(rig.rigConfig(config), names,
                                                  std::chrono::milliseconds(5000), rig.openers());
  parts.detector = makeDetector(config);
  parts.solver = makeSolver(config);
  Running r(config, std::move(parts));
  ControlClient c(r.config.control.socket.string());
  ASSERT_EQ(request(c, R"({"cmd":"start"})")["ok"], true);
  auto take = [&](int placement, const std::string& group) {
    rig.show(placement, group);
    const std::string before = currentStatus(c)["message"];
    r.press();
    return waitStatus(c, [&](const json& j) {
      return j["phase"] == "waiting-confirm" && j["message"] != before;
    });
  };
  json s = currentStatus(c);
  const int shots = s["shots"];
  for (int k = 0; k < shots; ++k) {
    s = take(0, s["group"]);
    ASSERT_EQ(s["guidance"]["last"]["accepted"], true) << s.dump();
  }
  ASSERT_EQ(s["placement"], 2) << s.dump();
  const std::string group = s["group"];

  // The first placement's pose again: too close, and the shot is asked again.
  s = take(0, group);
  EXPECT_NE(s["message"].get<std::string>().find("rejected: too close to placement 1"),
            std::string::npos)
      << s.dump();
  const json& last = s["guidance"]["last"];
  EXPECT_EQ(last["accepted"], false) << s.dump();
  ASSERT_EQ(last["reasons"].size(), 1u) << s.dump();
  EXPECT_NE(last["reasons"][0].get<std::string>().find("too close to placement 1"),
            std::string::npos);
  EXPECT_LT(last["closest_image_shift_px"].get<double>(), 1.0) << "the same pose, detection noise";
  EXPECT_EQ(s["placement"], 2);
  EXPECT_EQ(s["shot"], 1);
  EXPECT_FALSE(s["guidance"]["coverage_hints"].empty()) << s.dump();
  EXPECT_EQ(s["guidance"]["coverage_complete"], false);

  // Where the plan asks for it: accepted.
  s = take(1, group);
  EXPECT_EQ(s["guidance"]["last"]["accepted"], true) << s.dump();
  EXPECT_EQ(s["shot"], 2) << s.dump();
  EXPECT_TRUE(s["guidance"]["last"]["reasons"].empty());
  EXPECT_EQ(request(c, R"({"cmd":"abort"})")["ok"], true);
}

}  // namespace
}  // namespace spancal::daemon
