#pragma once
// The calibration session as a pure state machine: events in, actions out. It reads no clock,
// touches no device and no file; the service (service.hpp) turns its actions into lamps,
// frame sets, detection and solving jobs, commits and messages, and feeds the results back
// as events. Tests drive it directly.
//
//   Idle --start--> WaitingConfirm(placement k, shot j) --confirm--> Capturing
//   Capturing --detected: every camera of the shot sees the target--> accept, next shot
//                        (or Solving after the last shot of the last placement)
//   Capturing --detected: some camera does not--> reject with the reason, same shot again
//   Solving --solved + every gate passes--> commit (auto) or AwaitingCommit (act::Review)
//   Solving --solve failed / a gate fails--> Idle; the committed extrinsics stay
//   any --abort--> Idle (the committed extrinsics stay); retry redoes the last shot.
// A check session (ev::Start::check, docs/check.md) runs the check plan the same way, then
// act::Check instead of act::Solve; ev::Checked ends it with the check's verdict as outcome
// (lamp good only for "holds"). A check never commits.
// Start is refused while a camera of the plan is unavailable (named with the reason).
// Inputs in the wrong order (confirm before start, a second confirm while capturing, a
// bounce within the hold-off, the seated contact of another group, commit with nothing to
// commit) are refused with the reason, and nothing changes.
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "calib/core/extrinsics.hpp"
#include "daemon/common/quality_gates.hpp"
#include "daemon/common/session_plan.hpp"
#include "daemon/spancald/placement_guidance.hpp"
#include "daemon/spancald/view_outcome.hpp"

namespace spancal {
struct CalibrationResult;  // calib/controller/calibration_method.hpp
}  // namespace spancal

namespace spancal::daemon {

enum class Phase { Idle, WaitingConfirm, Capturing, Solving, AwaitingCommit };
std::string phaseName(Phase p);

struct SolveOutcome {
  bool ok = false;
  std::string error;  // when !ok: why the solve failed
  ExtrinsicsSolution solution;
  SolveDiagnostics diagnostics;  // leave-one-out, model fit, for the gates
  // The whole result, for the session's report (built from it, not solved again); null in
  // tests that drive the machine with a bare solution.
  std::shared_ptr<const CalibrationResult> result{};
};

namespace ev {
struct Start {
  std::string source;      // "client", "start" (GPIO)
  std::string session_id;  // chosen by the service
  // Cameras that cannot deliver frames now (missing at start, lost), with the reason: a
  // session is not started with any of them missing.
  std::map<std::string, std::string> unavailable{};
  bool check = false;  // a check session (the check plan; nothing is committed)
};
struct Confirm {
  std::string source;  // "client", "foot_switch", "confirm", "seated_<group>"
  std::int64_t time_ns = 0;
  // A seated contact's pin group (input role seated_<group>); empty for any other confirm.
  std::string seated_group{};
};
struct Abort {
  std::string source;
};
struct Retry {
  std::string source;
};
struct CommitRequest {
  std::string source;
};
struct Detected {
  std::uint64_t capture = 0;  // the Capture action's serial
  std::vector<ViewOutcome> views;
};
struct Solved {
  std::uint64_t job = 0;
  SolveOutcome outcome;
};
struct Committed {
  int revision = 0;
};
// A check session's answer (daemon/common/check_run.hpp).
struct Checked {
  std::uint64_t job = 0;
  bool ok = false;
  std::string verdict;  // checkVerdictName(): "holds", "moved", "does-not-fit", "cannot-tell"
  std::string summary;  // one line for the operator; when !ok, why the check failed
};
struct CommitFailed {
  std::string reason;
};
}  // namespace ev
using Event = std::variant<ev::Start, ev::Confirm, ev::Abort, ev::Retry, ev::CommitRequest,
                           ev::Detected, ev::Solved, ev::Committed, ev::CommitFailed, ev::Checked>;

enum class Lamp { Ready, Busy, Good, Bad };

namespace act {
struct Say {
  enum Level { Info, Warn } level = Info;
  std::string text;
};
struct SetLamp {
  Lamp lamp;
};
struct Beep {
  int ms = 0;
};
// Trigger one frame set and detect the target in `cameras`; answer with ev::Detected.
struct Capture {
  std::uint64_t serial = 0;
  int placement = 0;
  int shot = 0;
  std::string group;
  std::vector<std::string> cameras;
  int free_view = -1;  // the plan step's free view number (PlanPlacement::free_view), or -1
};
// The shot was judged (accepted or rejected, with the machine's message): for the "shot" event.
struct ShotJudged {
  int placement = 0;
  int shot = 0;
  bool accepted = false;
  std::string message;
  std::vector<ViewOutcome> views;
};
// Keep the images of this accepted shot in the session record.
struct Keep {
  int placement = 0;
  int shot = 0;
  int free_view = -1;  // a free view (issue 24): recorded as the session's free view this number
};
// Forget the images of a shot that is being redone.
struct Discard {
  int placement = 0;
  int shot = 0;
};
// Solve from every accepted shot; answer with ev::Solved.
struct Solve {
  std::uint64_t job = 0;
};
// Check the recorded check session against the committed extrinsics; answer with ev::Checked.
struct Check {
  std::uint64_t job = 0;
};
// Commit the last solve; answer with ev::Committed or ev::CommitFailed.
struct Commit {
  std::string session_id;
};
// The last solve passed its gates and waits for `commit` (auto_commit = false): write its report
// now, so that the person who decides has it to review before committing.
struct Review {
  std::string session_id;
};
struct SessionEnded {
  std::string session_id;
  // "committed", "rejected", "aborted", "failed"; a check: its verdict ("holds", "moved",
  // "does-not-fit", "cannot-tell"), "aborted" or "failed"
  std::string outcome;
};
}  // namespace act
using Action =
    std::variant<act::Say, act::SetLamp, act::Beep, act::Capture, act::ShotJudged, act::Keep,
                 act::Discard, act::Solve, act::Commit, act::SessionEnded, act::Check, act::Review>;

struct Reply {
  bool accepted = true;  // false: the input was refused (message says why)
  std::string message;
  std::vector<Action> actions;
};

struct SessionStatus {
  Phase phase = Phase::Idle;
  std::string session_id;
  bool check = false;                  // the session (running or last) is a check
  int placement = 0, placements = 0;   // 0-based current plan step, plan size (free views too)
  int free_view = -1, free_views = 0;  // the current step's free view number (-1: none); total
  int shot = 0, shots = 0;
  std::string group;
  std::string prompt;
  std::vector<std::string> expected_cameras;
  std::vector<ViewOutcome> last_views;       // of the last capture
  std::vector<std::string> last_rejections;  // why the last capture was rejected (empty: not)
  std::vector<std::pair<std::string, int>> accepted_views;  // per camera, this session
  std::optional<GateReport> last_gates;
  std::string last_message;
  // The guidance on the last detected shot (none before the first).
  std::optional<PlacementVerdict> last_verdict;
};

inline GuidanceConfig disabledGuidance() {
  GuidanceConfig g;
  g.enabled = false;
  return g;
}

// The operator guidance the machine applies to each detected shot (docs/daemon.md "Guidance")
// and the image size of every camera, for coverage. Off unless given.
struct GuidanceSetup {
  GuidanceConfig config = disabledGuidance();
  std::vector<guidance::CameraFrame> frames{};
};

class SessionMachine {
 public:
  SessionMachine(std::vector<PlanPlacement> plan, std::vector<std::string> cameras,
                 QualityGates gates, SessionBehaviour behaviour, GuidanceSetup guidance = {});

  Reply handle(const Event& e);
  SessionStatus status() const;
  // What the accepted shots still miss (image regions, attitudes): computed on each call.
  guidance::CoverageReport coverage() const;
  // The placements a check session runs (docs/check.md); empty: checks are refused.
  void setCheckPlan(std::vector<PlanPlacement> plan) { check_plan_ = std::move(plan); }
  bool checking() const { return check_; }
  Phase phase() const { return phase_; }
  const SolveOutcome* lastSolve() const { return solve_ ? &*solve_ : nullptr; }
  // Accepted shots as (placement, shot) pairs, in order: what the session record holds.
  const std::vector<std::pair<int, int>>& acceptedShots() const { return accepted_; }
  // The views of each accepted shot (parallel to acceptedShots()).
  const std::vector<std::vector<ViewOutcome>>& acceptedViews() const { return accepted_views_; }
  // The capture in flight (its serial), when capturing; 0 otherwise.
  std::uint64_t captureInFlight() const { return phase_ == Phase::Capturing ? serial_ : 0; }

 private:
  Reply onStart(const ev::Start& e);
  Reply onConfirm(const ev::Confirm& e);
  Reply onAbort(const ev::Abort& e);
  Reply onRetry(const ev::Retry& e);
  Reply onCommitRequest(const ev::CommitRequest& e);
  Reply onDetected(const ev::Detected& e);
  Reply onSolved(const ev::Solved& e);
  Reply onCommitted(const ev::Committed& e);
  Reply onCommitFailed(const ev::CommitFailed& e);
  Reply onChecked(const ev::Checked& e);
  Reply refuse(const std::string& why) const;
  void prompt(Reply& r);
  void end(Reply& r, const std::string& outcome, const std::string& why);
  const PlanShot& currentShot() const;
  std::string where() const;         // "placement 2 of 6, group B", "free view 3 of 30 (cam1)"
  std::string freeViewText() const;  // the current free view's prompt
  bool freeView() const { return plan_[static_cast<std::size_t>(placement_)].isFreeView(); }

  std::vector<PlanPlacement> plan_;  // of the running session: the calibration's or the check's
  std::vector<PlanPlacement> calibration_plan_, check_plan_;
  bool check_ = false;
  std::vector<std::string> cameras_;
  QualityGates gates_;
  SessionBehaviour behaviour_;
  GuidanceSetup guidance_;

  Phase phase_ = Phase::Idle;
  std::string session_id_;
  int placement_ = 0, shot_ = 0;
  std::uint64_t serial_ = 0;    // of the capture or solve in flight
  int committed_revision_ = 0;  // the last session's, once committed (a second commit is told)
  std::int64_t last_confirm_ns_ = 0;
  bool have_last_confirm_ = false;
  std::vector<std::pair<int, int>> accepted_;
  std::vector<std::vector<ViewOutcome>> accepted_views_;  // parallel to accepted_
  std::vector<ViewOutcome> last_views_;
  std::vector<std::string> last_rejections_;
  std::optional<PlacementVerdict> last_verdict_;
  std::optional<SolveOutcome> solve_;
  std::optional<GateReport> gates_report_;
  std::string last_message_;
};

}  // namespace spancal::daemon
