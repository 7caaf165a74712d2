// The session state machine, driven event by event: a whole session, rejections with their
// reason, inputs in the wrong order, abort and retry, gates, stale results.
#include <gtest/gtest.h>

#include "calib/render/render.hpp"
#include "daemon/spancald/placement_guidance.hpp"
#include "daemon/spancald/real_seams.hpp"
#include "daemon/spancald/session_machine.hpp"
#include "solution_fixture.hpp"
#include "tests/calib/render/rig.hpp"

namespace spancal::daemon {
namespace {

constexpr std::int64_t kSec = 1'000'000'000;

std::vector<PlanPlacement> plan(int n) {
  std::vector<PlanPlacement> p;
  for (int k = 0; k < n; ++k)
    p.push_back({"attitude {k} of {n}", {{"A", {"cam1"}}, {"B", {"cam2", "cam3"}}}});
  return p;
}

SessionMachine machine(int placements = 3, bool auto_commit = true) {
  QualityGates g;
  g.min_views_per_camera = placements;
  SessionBehaviour b;
  b.auto_commit = auto_commit;
  b.confirm_holdoff = std::chrono::milliseconds(500);
  return SessionMachine(plan(placements), {"cam1", "cam2", "cam3"}, g, b);
}

template <class A>
const A* find(const Reply& r) {
  for (const auto& a : r.actions)
    if (const A* x = std::get_if<A>(&a)) return x;
  return nullptr;
}

std::vector<ViewOutcome> seen(const std::vector<std::string>& cams, int points = 49) {
  std::vector<ViewOutcome> v;
  for (const auto& c : cams) v.push_back({c, true, points, ""});
  return v;
}

// Confirms and answers every capture with a full detection until the machine asks to solve.
std::uint64_t runToSolve(SessionMachine& m, std::int64_t& t) {
  for (int guard = 0; guard < 100; ++guard) {
    t += kSec;
    const Reply c = m.handle(ev::Confirm{"foot_switch", t});
    const auto* cap = find<act::Capture>(c);
    if (!cap) ADD_FAILURE() << "no capture: " << c.message;
    if (!cap) return 0;
    const Reply d = m.handle(ev::Detected{cap->serial, seen(cap->cameras)});
    if (const auto* s = find<act::Solve>(d)) return s->job;
  }
  ADD_FAILURE() << "never solved";
  return 0;
}

SolveOutcome goodSolve() {
  SolveOutcome o;
  o.ok = true;
  o.solution = spancal::testing::testSolution(1);
  return o;
}

TEST(SessionMachine, WholeSessionToCommit) {
  SessionMachine m = machine(3);
  const Reply s = m.handle(ev::Start{"client", "sess-1"});
  ASSERT_TRUE(s.accepted) << s.message;
  EXPECT_NE(s.message.find("placement 1 of 3, group A"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("attitude 1 of 3"), std::string::npos) << s.message;
  EXPECT_EQ(m.phase(), Phase::WaitingConfirm);
  std::int64_t t = 0;
  const std::uint64_t job = runToSolve(m, t);
  EXPECT_EQ(m.phase(), Phase::Solving);
  EXPECT_EQ(m.acceptedShots().size(), 6u);
  const Reply solved = m.handle(ev::Solved{job, goodSolve()});
  ASSERT_NE(find<act::Commit>(solved), nullptr) << solved.message;
  EXPECT_EQ(find<act::Review>(solved), nullptr);  // auto commit: the report follows the commit
  const Reply done = m.handle(ev::Committed{7});
  EXPECT_NE(done.message.find("committed as revision 7"), std::string::npos);
  ASSERT_NE(find<act::SessionEnded>(done), nullptr);
  EXPECT_EQ(find<act::SessionEnded>(done)->outcome, "committed");
  EXPECT_EQ(m.phase(), Phase::Idle);
  const auto st = m.status();
  EXPECT_EQ(st.accepted_views[1], (std::pair<std::string, int>{"cam2", 3}));
}

TEST(SessionMachine, ManualCommitWaitsForTheClient) {
  SessionMachine m = machine(3, false);
  m.handle(ev::Start{"client", "s"});
  std::int64_t t = 0;
  const auto job = runToSolve(m, t);
  const Reply solved = m.handle(ev::Solved{job, goodSolve()});
  EXPECT_EQ(find<act::Commit>(solved), nullptr);
  EXPECT_EQ(m.phase(), Phase::AwaitingCommit);
  // Its report is written for review before the commit (the service carries it out).
  ASSERT_NE(find<act::Review>(solved), nullptr) << solved.message;
  EXPECT_EQ(find<act::Review>(solved)->session_id, "s");
  EXPECT_NE(find<act::Commit>(m.handle(ev::CommitRequest{"client"})), nullptr);
  m.handle(ev::Committed{4});
  EXPECT_EQ(m.phase(), Phase::Idle);
  // A second commit of the same session says what happened to the first.
  const Reply again = m.handle(ev::CommitRequest{"client"});
  EXPECT_FALSE(again.accepted);
  EXPECT_NE(again.message.find("session s is already committed as revision 4"), std::string::npos)
      << again.message;
}

TEST(SessionMachine, ShotWithACameraThatDoesNotSeeTheTargetIsRejectedWithTheReason) {
  SessionMachine m = machine(3);
  m.handle(ev::Start{"client", "s"});
  const Reply c1 = m.handle(ev::Confirm{"client", kSec});
  m.handle(ev::Detected{find<act::Capture>(c1)->serial, seen({"cam1"})});
  // Group B: cam3 sees nothing.
  const Reply c2 = m.handle(ev::Confirm{"client", 2 * kSec});
  const auto* cap = find<act::Capture>(c2);
  ASSERT_NE(cap, nullptr);
  EXPECT_EQ(cap->group, "B");
  auto views = seen({"cam2"});
  views.push_back({"cam3", false, 0, "target not found"});
  const Reply d = m.handle(ev::Detected{cap->serial, views});
  EXPECT_FALSE(d.accepted);
  EXPECT_NE(d.message.find("rejected: cam3: target not found"), std::string::npos) << d.message;
  ASSERT_NE(find<act::SetLamp>(d), nullptr);
  EXPECT_EQ(find<act::SetLamp>(d)->lamp, Lamp::Bad);
  EXPECT_NE(find<act::Beep>(d), nullptr);
  EXPECT_EQ(m.phase(), Phase::WaitingConfirm);
  EXPECT_EQ(m.status().group, "B");  // same shot again
  // Too few circles is a rejection too.
  const Reply c3 = m.handle(ev::Confirm{"client", 3 * kSec});
  const Reply d3 =
      m.handle(ev::Detected{find<act::Capture>(c3)->serial, seen({"cam2", "cam3"}, 12)});
  EXPECT_NE(d3.message.find("only 12 circles (need 20)"), std::string::npos) << d3.message;
  // A lost camera's reason is passed on.
  const Reply c4 = m.handle(ev::Confirm{"client", 4 * kSec});
  auto lost = seen({"cam2"});
  lost.push_back({"cam3", false, 0, "camera lost (control-lost)"});
  EXPECT_NE(m.handle(ev::Detected{find<act::Capture>(c4)->serial, lost})
                .message.find("cam3: camera lost"),
            std::string::npos);
}

TEST(SessionMachine, InputsInTheWrongOrderAreRefusedAndChangeNothing) {
  SessionMachine m = machine(3);
  Reply r = m.handle(ev::Confirm{"client", kSec});
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.message.find("no session is running (start one first)"), std::string::npos);
  EXPECT_FALSE(m.handle(ev::Abort{"client"}).accepted);
  EXPECT_FALSE(m.handle(ev::Retry{"client"}).accepted);
  EXPECT_FALSE(m.handle(ev::CommitRequest{"client"}).accepted);
  EXPECT_EQ(m.phase(), Phase::Idle);

  m.handle(ev::Start{"client", "s"});
  r = m.handle(ev::Start{"start", "s2"});
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.message.find("is running"), std::string::npos);
  EXPECT_EQ(m.status().session_id, "s");

  // Wrong pin group's contact.
  r = m.handle(ev::Confirm{"seated_B", kSec, "B"});
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.message.find("should be seated on group A, not B"), std::string::npos) << r.message;
  EXPECT_EQ(m.phase(), Phase::WaitingConfirm);

  // Double confirm while capturing.
  r = m.handle(ev::Confirm{"seated_A", 2 * kSec, "A"});
  ASSERT_TRUE(r.accepted) << r.message;
  const auto serial = find<act::Capture>(r)->serial;
  r = m.handle(ev::Confirm{"foot_switch", 3 * kSec});
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.message.find("being captured (double confirm?)"), std::string::npos);
  EXPECT_EQ(find<act::Capture>(r), nullptr);
  m.handle(ev::Detected{serial, seen({"cam1"})});

  // Bounce: a confirm 120 ms after the accepted one.
  r = m.handle(ev::Confirm{"foot_switch", 2 * kSec + 120'000'000});
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.message.find("bounce, 120 ms after the previous confirm"), std::string::npos)
      << r.message;
  EXPECT_EQ(m.phase(), Phase::WaitingConfirm);
  EXPECT_TRUE(m.handle(ev::Confirm{"foot_switch", 3 * kSec}).accepted);
}

TEST(SessionMachine, StartIsRefusedWhileACameraIsUnavailableNamingIt) {
  SessionMachine m = machine(3);
  const Reply r = m.handle(ev::Start{"client", "s", {{"cam2", "missing at start: not answering"}}});
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.message.find("cam2: missing at start: not answering"), std::string::npos)
      << r.message;
  EXPECT_EQ(m.phase(), Phase::Idle);
  EXPECT_TRUE(m.handle(ev::Start{"client", "s"}).accepted);  // once it is back
}

TEST(SessionMachine, AbortAtAnyTimeEndsTheSessionWithoutCommitting) {
  for (int stage = 0; stage < 3; ++stage) {
    SessionMachine m = machine(2);
    m.handle(ev::Start{"client", "s"});
    std::uint64_t job = 0;
    std::uint64_t cap = 0;
    if (stage == 1) cap = find<act::Capture>(m.handle(ev::Confirm{"client", kSec}))->serial;
    std::int64_t t = 0;
    if (stage == 2) job = runToSolve(m, t);
    const Reply a = m.handle(ev::Abort{"client"});
    EXPECT_TRUE(a.accepted);
    EXPECT_NE(a.message.find("committed extrinsics are unchanged"), std::string::npos);
    EXPECT_EQ(find<act::SessionEnded>(a)->outcome, "aborted");
    EXPECT_EQ(m.phase(), Phase::Idle);
    // Results of work started before the abort are ignored.
    const Reply late = stage == 1 ? m.handle(ev::Detected{cap, seen({"cam1"})})
                                  : m.handle(ev::Solved{job, goodSolve()});
    EXPECT_EQ(find<act::Commit>(late), nullptr);
    EXPECT_EQ(m.phase(), Phase::Idle);
  }
}

TEST(SessionMachine, RetryRedoesTheLastShotOrCancelsTheCapture) {
  SessionMachine m = machine(2);
  m.handle(ev::Start{"client", "s"});
  const auto c = find<act::Capture>(m.handle(ev::Confirm{"client", kSec}))->serial;
  m.handle(ev::Detected{c, seen({"cam1"})});
  EXPECT_EQ(m.status().group, "B");
  Reply r = m.handle(ev::Retry{"retry"});
  ASSERT_NE(find<act::Discard>(r), nullptr);
  EXPECT_EQ(find<act::Discard>(r)->shot, 0);
  EXPECT_EQ(m.status().group, "A");
  EXPECT_TRUE(m.acceptedShots().empty());
  // Retry while capturing: the capture's answer is stale.
  const auto c2 = find<act::Capture>(m.handle(ev::Confirm{"client", 2 * kSec}))->serial;
  m.handle(ev::Retry{"client"});
  EXPECT_EQ(m.phase(), Phase::WaitingConfirm);
  m.handle(ev::Detected{c2, seen({"cam1"})});
  EXPECT_TRUE(m.acceptedShots().empty());
  EXPECT_EQ(m.status().group, "A");
}

TEST(SessionMachine, FailingGateOrFailedSolveKeepsThePreviousExtrinsics) {
  {
    SessionMachine m = machine(3);
    m.handle(ev::Start{"client", "s"});
    std::int64_t t = 0;
    const auto job = runToSolve(m, t);
    SolveOutcome o = goodSolve();
    o.solution.cameras[2].rms_px = 2.5;
    const Reply r = m.handle(ev::Solved{job, o});
    EXPECT_FALSE(r.accepted);
    EXPECT_EQ(find<act::Commit>(r), nullptr);
    EXPECT_NE(r.message.find("cam3: max_camera_rms_px 2.5 px > 0.8 px"), std::string::npos)
        << r.message;
    EXPECT_EQ(find<act::SessionEnded>(r)->outcome, "rejected");
    ASSERT_TRUE(m.status().last_gates);
    EXPECT_FALSE(m.status().last_gates->pass);
  }
  {
    SessionMachine m = machine(3);
    m.handle(ev::Start{"client", "s"});
    std::int64_t t = 0;
    const auto job = runToSolve(m, t);
    SolveOutcome o;
    o.error = "camera cam3 shares no placement with the base";
    const Reply r = m.handle(ev::Solved{job, o});
    EXPECT_EQ(find<act::Commit>(r), nullptr);
    EXPECT_NE(r.message.find("solve failed: camera cam3"), std::string::npos);
  }
}

TEST(QualityGates, EachGateCanFailAndSaysWhy) {
  const auto s = spancal::testing::testSolution(1);
  const std::vector<std::string> cams{"cam1", "cam2", "cam3"};
  std::map<std::string, int> views{{"cam1", 6}, {"cam2", 6}, {"cam3", 6}};
  QualityGates g;
  SolveDiagnostics d;
  EXPECT_TRUE(evaluateGates(g, s, views, cams, d).pass);
  auto failsWith = [&](QualityGates gg, std::map<std::string, int> vv, SolveDiagnostics dd,
                       const std::string& text) {
    const GateReport r = evaluateGates(gg, s, vv, cams, dd);
    EXPECT_FALSE(r.pass) << text;
    std::string all;
    for (const auto& f : r.failures) all += f + "\n";
    EXPECT_NE(all.find(text), std::string::npos) << all;
  };
  QualityGates tight = g;
  tight.max_rms_px = 0.01;
  failsWith(tight, views, d, "fit: max_rms_px 0.04 px > 0.01 px");
  tight = g;
  // The gates judge the camera's 1σ, the 3-D norm (docs/conventions.md): 2″ and 0.05 mm per
  // axis are 2√3″ and 0.05√3 mm, so a limit between the two readings fails.
  tight.max_sigma_rotation_arcsec = 3;
  failsWith(tight, views, d, "cam2: max_sigma_rotation_arcsec 3.464\" > 3\"");
  tight = g;
  tight.max_sigma_translation_mm = 0.07;
  failsWith(tight, views, d, "cam3: max_sigma_translation_mm 0.0866 mm > 0.07 mm");
  auto few = views;
  few["cam2"] = 1;
  failsWith(g, few, d, "cam2: min_views_per_camera 1 < 3");
  SolveDiagnostics loo{90, 0.1, true};
  failsWith(g, views, loo, "fit: max_leave_one_out_arcsec 90\" > 60\"");
  SolveDiagnostics loo2{1, 5, true};
  failsWith(g, views, loo2, "fit: max_leave_one_out_mm 5 mm > 2 mm");
  // The method's model-fit gate (method R's rod gate) refuses with its findings.
  SolveDiagnostics misfit;
  misfit.model_fit_checked = true;
  misfit.model_fit_pass = false;
  misfit.model_fit_message = "rod group B offset: check the pin distance";
  failsWith(g, views, misfit,
            "fit: the model does not fit the session: rod group B offset: check the pin distance");
}

// A view of 30 detected circles, shifted `dx` px in the image: enough for the guidance.
ViewOutcome gridView(const std::string& cam, double dx) {
  ViewOutcome v{cam, true, 30, ""};
  v.width = 1000;
  v.height = 800;
  for (int i = 0; i < 30; ++i)
    v.circles.push_back({i, Eigen::Vector2d(300 + 10 * (i % 6) + dx, 300 + 10 * (i / 6))});
  return v;
}

SessionMachine guidedMachine(GuidanceConfig g) {
  QualityGates gates;
  gates.min_points_per_view = 20;
  std::vector<PlanPlacement> p(3, PlanPlacement{"attitude {k}", {{"", {"cam1"}}}});
  return SessionMachine(p, {"cam1"}, gates, SessionBehaviour{},
                        GuidanceSetup{g, {{"cam1", 1000, 800}}});
}

// The machine's own guidance: a repeat of an accepted shot is rejected (same shot again, the
// reason in the message, the status and the shot action; the images discarded, not kept);
// with TooClose in warn_only it is accepted with a warning and kept.
TEST(SessionMachine, GuidanceRejectsARepeatAndWarnsWhenWarnOnly) {
  for (const bool warn_only : {false, true}) {
    GuidanceConfig g;
    g.limits.min_points = 20;
    if (warn_only) g.warn_only = {guidance::FindingKind::TooClose};
    SessionMachine m = guidedMachine(g);
    ASSERT_TRUE(m.handle(ev::Start{"client", "sess-g"}).accepted);
    Reply c = m.handle(ev::Confirm{"foot_switch", kSec});
    const auto* cap = find<act::Capture>(c);
    ASSERT_NE(cap, nullptr);
    const Reply first = m.handle(ev::Detected{cap->serial, {gridView("cam1", 0)}});
    ASSERT_TRUE(first.accepted) << first.message;
    ASSERT_NE(find<act::Keep>(first), nullptr);
    EXPECT_EQ(find<act::Keep>(first)->placement, 0);
    ASSERT_TRUE(m.status().last_verdict.has_value());
    EXPECT_TRUE(m.status().last_verdict->assessed);

    c = m.handle(ev::Confirm{"foot_switch", 2 * kSec});
    cap = find<act::Capture>(c);
    ASSERT_NE(cap, nullptr);
    const Reply again = m.handle(ev::Detected{cap->serial, {gridView("cam1", 0.2)}});
    const auto* judged = find<act::ShotJudged>(again);
    ASSERT_NE(judged, nullptr);
    EXPECT_EQ(judged->placement, 1);
    if (!warn_only) {
      EXPECT_FALSE(again.accepted);
      EXPECT_FALSE(judged->accepted);
      EXPECT_NE(again.message.find("rejected: too close to placement 1"), std::string::npos)
          << again.message;
      EXPECT_NE(find<act::Discard>(again), nullptr);
      EXPECT_EQ(find<act::Keep>(again), nullptr);
      EXPECT_EQ(m.acceptedShots().size(), 1u);
      ASSERT_EQ(m.status().last_rejections.size(), 1u);
      EXPECT_NE(m.status().last_rejections[0].find("too close"), std::string::npos);
    } else {
      EXPECT_TRUE(again.accepted) << again.message;
      EXPECT_TRUE(judged->accepted);
      EXPECT_NE(find<act::Keep>(again), nullptr);
      EXPECT_EQ(m.acceptedShots().size(), 2u);
      EXPECT_TRUE(m.status().last_rejections.empty());
      bool warned = false;
      for (const auto& x : again.actions)
        if (const auto* say = std::get_if<act::Say>(&x))
          warned = warned || (say->level == act::Say::Warn &&
                              say->text.find("accepted with a warning: ") != std::string::npos);
      EXPECT_TRUE(warned);
    }
    // Coverage is the machine's too: one region seen of the image, hints for the rest.
    EXPECT_FALSE(m.coverage().complete);
    EXPECT_FALSE(m.coverage().hints.empty());
  }
}

// A coverage hint only while a shot still to come can follow it: after the first of three
// placements yes, after the last none (the plan is complete), and none in a check session.
TEST(SessionMachine, CoverageHintsOnlyWhileALaterShotCanFollowThem) {
  GuidanceConfig g;
  g.limits.min_points = 20;
  SessionMachine m = guidedMachine(g);
  ASSERT_TRUE(m.handle(ev::Start{"client", "sess-h"}).accepted);
  for (int k = 0; k < 3; ++k) {
    const Reply c = m.handle(ev::Confirm{"foot_switch", (k + 1) * kSec});
    const auto* cap = find<act::Capture>(c);
    ASSERT_NE(cap, nullptr);
    ASSERT_TRUE(m.handle(ev::Detected{cap->serial, {gridView("cam1", 40.0 * k)}}).accepted);
    EXPECT_FALSE(m.coverage().complete) << "one region of the image only";
    if (k < 2)
      EXPECT_FALSE(m.coverage().hints.empty()) << "placement " << k + 1 << " of 3";
    else
      EXPECT_TRUE(m.coverage().hints.empty()) << "after the last shot: " << m.coverage().hints[0];
  }
  m.handle(ev::Abort{"client"});
  m.setCheckPlan({PlanPlacement{"attitude {k}", {{"", {"cam1"}}}}});
  ASSERT_TRUE(m.handle(ev::Start{"client", "check-h", {}, true}).accepted);
  EXPECT_TRUE(m.coverage().hints.empty()) << "a check: " << m.coverage().hints[0];
}

// The service's rule selection: a repeat of an accepted shot is too close (rejected, or only
// warned with warn_only), not-seen is left to the machine, and guidance can be switched off.
TEST(PlacementGuidance, RepeatIsTooCloseUnlessWarnOnlyAndNotSeenIsTheMachines) {
  const auto view = gridView;
  GuidanceConfig g;
  g.limits.min_points = 20;
  const std::vector<std::pair<int, int>> shots{{0, 0}};
  const std::vector<std::vector<ViewOutcome>> views{{view("cam1", 0)}};
  const PlacementVerdict same =
      judgePlacement(g, 1, 0, {view("cam1", 0.2)}, {"cam1"}, shots, views);
  ASSERT_EQ(same.rejections.size(), 1u);
  EXPECT_NE(same.rejections[0].find("too close to placement 1"), std::string::npos);
  EXPECT_TRUE(
      judgePlacement(g, 1, 0, {view("cam1", 40)}, {"cam1"}, shots, views).rejections.empty());

  ViewOutcome lost{"cam1", false, 0, "no frame"};
  EXPECT_TRUE(judgePlacement(g, 1, 0, {lost}, {"cam1"}, shots, views).rejections.empty());

  g.warn_only = {guidance::FindingKind::TooClose};
  const PlacementVerdict warned =
      judgePlacement(g, 1, 0, {view("cam1", 0.2)}, {"cam1"}, shots, views);
  EXPECT_TRUE(warned.rejections.empty());
  EXPECT_EQ(warned.warnings.size(), 1u);
  g.enabled = false;
  EXPECT_FALSE(judgePlacement(g, 1, 0, {view("cam1", 0.2)}, {"cam1"}, shots, views).assessed);

  const guidance::CoverageReport cov = coverageOf(g, {{"cam1", 1000, 800}}, shots, views);
  EXPECT_FALSE(cov.complete);
  EXPECT_FALSE(cov.hints.empty());
}

// "Too oblique" needs the plate's attitude: the grid detector gives it (homography of the
// detected centres), and the service passes it for the shot being judged.
TEST(PlacementGuidance, GridDetectorGivesThePoseAndAnObliqueShotIsRejected) {
  DaemonConfig cfg;
  cfg.cameras.push_back({});
  cfg.cameras[0].name = "cam1";
  cfg.cameras[0].intrinsics = testrig::referenceCamera();
  const CircleGridTarget target(cfg.grid);
  const MethodDetector detector(cfg);
  auto shot = [&](double tilt_deg, double x_mm) {
    const Pose T = testrig::targetPose(800, tilt_deg * M_PI / 180, 0.3, 0.1, x_mm);
    RenderOptions o;
    o.noise_sigma = 1;
    o.blur_sigma_px = 0.8;
    o.supersample = 4;
    ViewOutcome v = detector.detect(
        "cam1", render(cfg.cameras[0].intrinsics, T, sceneFromCircleGrid(target), o));
    EXPECT_TRUE(v.found) << v.reason;
    EXPECT_TRUE(v.T_cam_target.has_value());
    if (v.T_cam_target) {
      EXPECT_LT(poseDifference(T, *v.T_cam_target).rotation_arcsec, 3600.0) << tilt_deg;
    }
    return v;
  };
  GuidanceConfig g;
  g.limits.max_obliquity_deg = 40;
  const std::vector<std::pair<int, int>> none;
  const std::vector<std::vector<ViewOutcome>> no_views;
  const PlacementVerdict steep = judgePlacement(g, 1, 0, {shot(45, 0)}, {"cam1"}, none, no_views);
  ASSERT_EQ(steep.rejections.size(), 1u);
  EXPECT_NE(steep.rejections[0].find("too oblique for camera cam1"), std::string::npos);
  const ViewOutcome mild = shot(20, 0);
  EXPECT_TRUE(judgePlacement(g, 1, 0, {mild}, {"cam1"}, none, no_views).rejections.empty());
  // Against an earlier shot, "too close" stays the image-shift rule: 60 mm across is not close.
  const std::vector<std::pair<int, int>> one{{0, 0}};
  EXPECT_TRUE(judgePlacement(g, 1, 0, {shot(22, 60)}, {"cam1"}, one, {{mild}}).rejections.empty());
}

}  // namespace
}  // namespace spancal::daemon

namespace spancal::daemon {
namespace {

// A check session (docs/check.md): the check plan, act::Check instead of a solve, the check's
// verdict as the outcome, lamp good only when the calibration holds, never a commit.
TEST(SessionMachine, CheckSessionRunsTheCheckPlanAndNeverCommits) {
  SessionMachine m = machine(3);
  // No check plan: refused with the reason.
  Reply r = m.handle(ev::Start{"client", "chk-0", {}, true});
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.message.find("no check plan"), std::string::npos) << r.message;
  EXPECT_EQ(m.phase(), Phase::Idle);

  m.setCheckPlan(plan(1));
  for (const std::string verdict : {"holds", "moved"}) {
    r = m.handle(ev::Start{"client", "chk-" + verdict, {}, true});
    ASSERT_TRUE(r.accepted) << r.message;
    EXPECT_TRUE(m.checking());
    EXPECT_TRUE(m.status().check);
    EXPECT_EQ(m.status().placements, 1);
    EXPECT_NE(r.message.find("placement 1 of 1"), std::string::npos) << r.message;
    std::int64_t t = 10 * kSec;
    std::uint64_t job = 0;
    for (int shot = 0; shot < 2 && !job; ++shot) {
      t += kSec;
      const Reply c = m.handle(ev::Confirm{"foot_switch", t});
      const auto* cap = find<act::Capture>(c);
      ASSERT_NE(cap, nullptr) << c.message;
      const Reply d = m.handle(ev::Detected{cap->serial, seen(cap->cameras)});
      EXPECT_EQ(find<act::Solve>(d), nullptr) << "a check is not solved as a calibration";
      if (const auto* k = find<act::Check>(d)) job = k->job;
    }
    ASSERT_NE(job, 0u);
    EXPECT_EQ(m.phase(), Phase::Solving);
    // Commit is refused while the check runs; a solve answer is not the check's.
    EXPECT_FALSE(m.handle(ev::CommitRequest{"client"}).accepted);
    EXPECT_EQ(find<act::Commit>(m.handle(ev::Solved{job, goodSolve()})), nullptr);
    EXPECT_EQ(m.phase(), Phase::Solving);
    // A stale answer is ignored.
    m.handle(ev::Checked{job + 7, true, "holds", "stale"});
    EXPECT_EQ(m.phase(), Phase::Solving);
    const Reply done = m.handle(ev::Checked{job, true, verdict, "cam3 moved 0.1 mm"});
    EXPECT_EQ(m.phase(), Phase::Idle);
    const auto* ended = find<act::SessionEnded>(done);
    ASSERT_NE(ended, nullptr);
    EXPECT_EQ(ended->outcome, verdict);
    EXPECT_EQ(find<act::Commit>(done), nullptr);
    const auto* lamp = find<act::SetLamp>(done);
    ASSERT_NE(lamp, nullptr);
    EXPECT_EQ(lamp->lamp, verdict == "holds" ? Lamp::Good : Lamp::Bad);
    EXPECT_NE(done.message.find("cam3 moved"), std::string::npos) << done.message;
  }
  // A failed check says why; the next calibration session runs the calibration plan again.
  r = m.handle(ev::Start{"client", "chk-f", {}, true});
  ASSERT_TRUE(r.accepted);
  r = m.handle(ev::Abort{"client"});
  EXPECT_NE(r.message.find("check chk-f aborted"), std::string::npos) << r.message;
  r = m.handle(ev::Start{"client", "cal-2"});
  ASSERT_TRUE(r.accepted);
  EXPECT_FALSE(m.checking());
  EXPECT_EQ(m.status().placements, 3);
}

}  // namespace
}  // namespace spancal::daemon
