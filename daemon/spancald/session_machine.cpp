#include "daemon/spancald/session_machine.hpp"

#include <algorithm>
#include <map>

namespace spancal::daemon {

namespace {

std::string replaceAll(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
  return s;
}

// Placements and free views of a plan (free views follow the placements).
int freeViewsOf(const std::vector<PlanPlacement>& plan) {
  return static_cast<int>(std::count_if(plan.begin(), plan.end(),
                                        [](const PlanPlacement& p) { return p.isFreeView(); }));
}

template <class... F>
struct Overload : F... {
  using F::operator()...;
};
template <class... F>
Overload(F...) -> Overload<F...>;

}  // namespace

std::string phaseName(Phase p) {
  switch (p) {
    case Phase::Idle:
      return "idle";
    case Phase::WaitingConfirm:
      return "waiting-confirm";
    case Phase::Capturing:
      return "capturing";
    case Phase::Solving:
      return "solving";
    case Phase::AwaitingCommit:
      return "awaiting-commit";
  }
  return "?";
}

SessionMachine::SessionMachine(std::vector<PlanPlacement> plan, std::vector<std::string> cameras,
                               QualityGates gates, SessionBehaviour behaviour,
                               GuidanceSetup guidance)
    : plan_(plan),
      calibration_plan_(std::move(plan)),
      cameras_(std::move(cameras)),
      gates_(gates),
      behaviour_(behaviour),
      guidance_(std::move(guidance)) {}

Reply SessionMachine::handle(const Event& e) {
  Reply r = std::visit(Overload{[&](const ev::Start& x) { return onStart(x); },
                                [&](const ev::Confirm& x) { return onConfirm(x); },
                                [&](const ev::Abort& x) { return onAbort(x); },
                                [&](const ev::Retry& x) { return onRetry(x); },
                                [&](const ev::CommitRequest& x) { return onCommitRequest(x); },
                                [&](const ev::Detected& x) { return onDetected(x); },
                                [&](const ev::Solved& x) { return onSolved(x); },
                                [&](const ev::Committed& x) { return onCommitted(x); },
                                [&](const ev::CommitFailed& x) { return onCommitFailed(x); },
                                [&](const ev::Checked& x) { return onChecked(x); }},
                       e);
  if (!r.message.empty()) last_message_ = r.message;
  return r;
}

Reply SessionMachine::refuse(const std::string& why) const {
  Reply r;
  r.accepted = false;
  r.message = why;
  r.actions.push_back(act::Say{act::Say::Warn, why});
  return r;
}

const PlanShot& SessionMachine::currentShot() const {
  return plan_[static_cast<std::size_t>(placement_)].shots[static_cast<std::size_t>(shot_)];
}

std::string SessionMachine::where() const {
  const auto& pl = plan_[static_cast<std::size_t>(placement_)];
  const int free = freeViewsOf(plan_);
  if (pl.isFreeView())
    return "free view " + std::to_string(pl.free_view + 1) + " of " + std::to_string(free) + " (" +
           currentShot().cameras.front() + ")";
  std::string s = "placement " + std::to_string(placement_ + 1) + " of " +
                  std::to_string(static_cast<int>(plan_.size()) - free);
  if (pl.shots.size() > 1 || !currentShot().group.empty())
    s += ", group " + currentShot().group + " (" + std::to_string(shot_ + 1) + " of " +
         std::to_string(pl.shots.size()) + ")";
  return s;
}

std::string SessionMachine::freeViewText() const {
  // The guidance's prompt (placement_guidance): which corner or edge, which tilt, how near —
  // numbered among this camera's free views, as the schedule is.
  const std::string& camera = currentShot().cameras.front();
  int k = 0, n = 0;
  for (std::size_t i = 0; i < plan_.size(); ++i)
    if (plan_[i].isFreeView() && plan_[i].shots.front().cameras.front() == camera) {
      k += static_cast<int>(i) < placement_;
      ++n;
    }
  return freeViewPrompt(camera, k, n);
}

void SessionMachine::prompt(Reply& r) {
  if (freeView()) {
    const std::string msg = where() + ": " + freeViewText() + ". Then confirm.";
    r.actions.push_back(act::Say{act::Say::Info, msg});
    r.actions.push_back(act::SetLamp{Lamp::Ready});
    if (r.message.empty()) r.message = msg;
    return;
  }
  std::string text = plan_[static_cast<std::size_t>(placement_)].prompt;
  text = replaceAll(text, "{k}", std::to_string(placement_ + 1));
  text = replaceAll(text, "{n}", std::to_string(plan_.size()));
  std::string cams;
  for (const auto& c : currentShot().cameras) cams += (cams.empty() ? "" : ", ") + c;
  // Method R seats the target on a pin group; method L places the bar where the cameras of
  // the shot (a pair) both see it.
  const std::string msg =
      where() + ": " + text + ". " +
      (currentShot().group.empty() ? "Place the target where " + cams + " see it and confirm."
                                   : "Seat the target on group " + currentShot().group +
                                         " (seen by " + cams + ") and confirm.");
  r.actions.push_back(act::Say{act::Say::Info, msg});
  r.actions.push_back(act::SetLamp{Lamp::Ready});
  if (r.message.empty()) r.message = msg;
}

void SessionMachine::end(Reply& r, const std::string& outcome, const std::string& why) {
  // Good: a calibration committed, or a check that found the calibration holds.
  const bool good = outcome == "committed" || (check_ && outcome == "holds");
  r.actions.push_back(act::Say{good ? act::Say::Info : act::Say::Warn, why});
  // The lamp first: the ended event then carries the lamp the operator sees.
  r.actions.push_back(act::SetLamp{good ? Lamp::Good : Lamp::Bad});
  r.actions.push_back(act::SessionEnded{session_id_, outcome});
  r.message = why;
  phase_ = Phase::Idle;
  ++serial_;  // anything still in flight is stale from now on
}

Reply SessionMachine::onStart(const ev::Start& e) {
  if (phase_ != Phase::Idle)
    return refuse("start ignored (from " + e.source + "): session " + session_id_ +
                  " is running (" + phaseName(phase_) + ", " + where() + "); abort it first");
  if (e.check && check_plan_.empty())
    return refuse("check refused (from " + e.source + "): no check plan is configured");
  if (!e.check && calibration_plan_.empty())
    return refuse("start refused: the placement plan is empty");
  if (!e.unavailable.empty()) {
    std::string why;
    for (const auto& [cam, reason] : e.unavailable)
      why += (why.empty() ? "" : "; ") + cam + ": " + reason;
    return refuse("start refused (from " + e.source + "): camera" +
                  (e.unavailable.size() > 1 ? "s" : "") + " unavailable: " + why);
  }
  phase_ = Phase::WaitingConfirm;
  check_ = e.check;
  plan_ = check_ ? check_plan_ : calibration_plan_;
  session_id_ = e.session_id;
  placement_ = shot_ = 0;
  accepted_.clear();
  accepted_views_.clear();
  last_views_.clear();
  last_rejections_.clear();
  last_verdict_.reset();
  solve_.reset();
  gates_report_.reset();
  have_last_confirm_ = false;
  committed_revision_ = 0;
  Reply r;
  const int free = freeViewsOf(plan_), placements = static_cast<int>(plan_.size()) - free;
  r.actions.push_back(act::Say{
      act::Say::Info,
      std::string(check_ ? "check" : "session") + " " + session_id_ + " started by " + e.source +
          ": " + std::to_string(placements) + " placement" + (placements == 1 ? "" : "s") +
          (free > 0 ? " and " + std::to_string(free) + " free view" + (free == 1 ? "" : "s")
                    : "")});
  prompt(r);
  return r;
}

Reply SessionMachine::onConfirm(const ev::Confirm& e) {
  const std::string who = "confirm from " + e.source;
  switch (phase_) {
    case Phase::Idle:
      return refuse(who + " ignored: no session is running (start one first)");
    case Phase::Capturing:
      return refuse(who + " ignored: " + where() + " is being captured (double confirm?)");
    case Phase::Solving:
      return refuse(who + " ignored: the session is being solved");
    case Phase::AwaitingCommit:
      return refuse(who + " ignored: the plan is complete; commit or abort");
    case Phase::WaitingConfirm:
      break;
  }
  const auto holdoff_ns = std::chrono::nanoseconds(behaviour_.confirm_holdoff).count();
  if (have_last_confirm_ && e.time_ns - last_confirm_ns_ < holdoff_ns)
    return refuse(who + " ignored: bounce, " +
                  std::to_string((e.time_ns - last_confirm_ns_) / 1'000'000) +
                  " ms after the previous confirm (hold-off " +
                  std::to_string(behaviour_.confirm_holdoff.count()) + " ms)");
  if (!e.seated_group.empty() && freeView())
    return refuse(who + " ignored: " + where() +
                  " is held freely, not seated on a pin group (use the foot switch)");
  if (!e.seated_group.empty() && e.seated_group != currentShot().group)
    return refuse(who + " ignored: the target should be seated on group " + currentShot().group +
                  ", not " + e.seated_group);
  have_last_confirm_ = true;
  last_confirm_ns_ = e.time_ns;
  phase_ = Phase::Capturing;
  Reply r;
  r.message = where() + ": capturing";
  r.actions.push_back(act::SetLamp{Lamp::Busy});
  r.actions.push_back(act::Capture{++serial_, placement_, shot_, currentShot().group,
                                   currentShot().cameras,
                                   plan_[static_cast<std::size_t>(placement_)].free_view});
  return r;
}

Reply SessionMachine::onDetected(const ev::Detected& e) {
  if (phase_ != Phase::Capturing || e.capture != serial_) {
    Reply r;
    r.actions.push_back(act::Say{act::Say::Info, "stale detection result ignored"});
    return r;
  }
  last_views_ = e.views;
  Reply r;
  // The guidance judges the shot against the shots accepted so far (a pure function of them).
  try {
    last_verdict_ = judgePlacement(guidance_.config, placement_, shot_, e.views,
                                   currentShot().cameras, accepted_, accepted_views_);
  } catch (const std::exception& x) {
    last_verdict_.reset();
    r.actions.push_back(act::Say{act::Say::Warn, std::string("guidance failed: ") + x.what()});
  }
  std::vector<std::string> problems;
  for (const auto& cam : currentShot().cameras) {
    const auto it = std::find_if(e.views.begin(), e.views.end(),
                                 [&](const ViewOutcome& v) { return v.camera == cam; });
    if (it == e.views.end())
      problems.push_back(cam + ": no result");
    else if (!it->found)
      problems.push_back(cam + ": " + it->reason);
    else if (it->points < gates_.min_points_per_view)
      problems.push_back(cam + ": only " + std::to_string(it->points) + " circles (need " +
                         std::to_string(gates_.min_points_per_view) + ")");
  }
  if (problems.empty() && last_verdict_)  // guidance compares views that were seen
    problems.insert(problems.end(), last_verdict_->rejections.begin(),
                    last_verdict_->rejections.end());
  last_rejections_ = problems;
  std::string found;
  for (const auto& v : e.views)
    found += (found.empty() ? "" : ", ") + v.camera + " " + std::to_string(v.points);
  if (!problems.empty()) {
    std::string why;
    for (const auto& p : problems) why += (why.empty() ? "" : "; ") + p;
    r.accepted = false;
    r.message = where() + " rejected: " + why;
    r.actions.push_back(act::Say{act::Say::Warn, r.message});
    r.actions.push_back(act::SetLamp{Lamp::Bad});  // before the verdict: its event carries it
    r.actions.push_back(act::ShotJudged{placement_, shot_, false, r.message, e.views});
    r.actions.push_back(act::Beep{600});
    r.actions.push_back(act::Discard{placement_, shot_});
    phase_ = Phase::WaitingConfirm;
    return r;
  }
  accepted_.emplace_back(placement_, shot_);
  accepted_views_.push_back(e.views);
  const std::string done = where() + " accepted (circles: " + found + ")";
  const int judged_placement = placement_, judged_shot = shot_;
  r.actions.push_back(
      act::Keep{placement_, shot_, plan_[static_cast<std::size_t>(placement_)].free_view});
  r.actions.push_back(act::Say{act::Say::Info, done});
  if (last_verdict_)
    for (const auto& w : last_verdict_->warnings)
      r.actions.push_back(act::Say{act::Say::Warn, where() + " accepted with a warning: " + w});
  r.actions.push_back(act::SetLamp{Lamp::Good});
  r.actions.push_back(act::Beep{80});
  if (++shot_ >= static_cast<int>(plan_[static_cast<std::size_t>(placement_)].shots.size())) {
    shot_ = 0;
    ++placement_;
  }
  if (placement_ >= static_cast<int>(plan_.size())) {
    placement_ = static_cast<int>(plan_.size()) - 1;
    shot_ = static_cast<int>(plan_.back().shots.size()) - 1;
    phase_ = Phase::Solving;
    const std::string next = check_ ? "checking against the committed extrinsics" : "solving";
    r.actions.push_back(act::Say{act::Say::Info, "plan complete: " + next});
    r.actions.push_back(act::SetLamp{Lamp::Busy});
    if (check_)
      r.actions.push_back(act::Check{++serial_});
    else
      r.actions.push_back(act::Solve{++serial_});
    r.message = done + "; plan complete: " + next;
    r.actions.push_back(act::ShotJudged{judged_placement, judged_shot, true, r.message, e.views});
    return r;
  }
  phase_ = Phase::WaitingConfirm;
  prompt(r);
  r.message = done + ". Next: " + r.message;
  r.actions.push_back(act::ShotJudged{judged_placement, judged_shot, true, r.message, e.views});
  return r;
}

Reply SessionMachine::onChecked(const ev::Checked& e) {
  if (phase_ != Phase::Solving || !check_ || e.job != serial_) {
    Reply r;
    r.actions.push_back(act::Say{act::Say::Info, "stale check result ignored"});
    return r;
  }
  Reply r;
  if (!e.ok) {
    end(r, "failed", "check " + session_id_ + " failed: " + e.summary);
    r.accepted = false;
    return r;
  }
  end(r, e.verdict, "check " + session_id_ + ": " + e.summary);
  r.accepted = e.verdict == "holds";
  return r;
}

Reply SessionMachine::onSolved(const ev::Solved& e) {
  if (phase_ != Phase::Solving || check_ || e.job != serial_) {
    Reply r;
    r.actions.push_back(act::Say{act::Say::Info, "stale solve result ignored"});
    return r;
  }
  Reply r;
  solve_ = e.outcome;
  if (!e.outcome.ok) {
    end(r, "failed",
        "session " + session_id_ + ": solve failed: " + e.outcome.error +
            "; the committed extrinsics are unchanged");
    r.accepted = false;
    return r;
  }
  // The coverage gate counts placement views: a free view tells a camera's intrinsics only.
  std::map<std::string, int> views;
  for (std::size_t i = 0; i < accepted_views_.size(); ++i)
    if (!plan_[static_cast<std::size_t>(accepted_[i].first)].isFreeView())
      for (const auto& v : accepted_views_[i])
        if (v.found) ++views[v.camera];
  gates_report_ = evaluateGates(gates_, e.outcome.solution, views, cameras_, e.outcome.diagnostics);
  if (!gates_report_->pass) {
    std::string why;
    for (const auto& f : gates_report_->failures) why += (why.empty() ? "" : "; ") + f;
    end(r, "rejected",
        "session " + session_id_ + " rejected by the quality gates: " + why +
            "; the committed extrinsics are unchanged");
    r.accepted = false;
    return r;
  }
  if (behaviour_.auto_commit) {
    r.actions.push_back(act::Commit{session_id_});
    r.message = "every quality gate passed: committing";
  } else {
    phase_ = Phase::AwaitingCommit;
    r.message =
        "every quality gate passed: review the report (`spancal status` names it), then "
        "`spancal commit` to make it the calibration in force";
    r.actions.push_back(act::Say{act::Say::Info, r.message});
    r.actions.push_back(act::SetLamp{Lamp::Ready});  // waiting for a person again, not busy
    r.actions.push_back(act::Review{session_id_});
  }
  return r;
}

Reply SessionMachine::onCommitRequest(const ev::CommitRequest& e) {
  if (check_ && phase_ != Phase::Idle)
    return refuse("commit from " + e.source + " refused: a check session commits nothing");
  if (phase_ == Phase::Idle && committed_revision_ > 0)
    return refuse("commit from " + e.source + " refused: session " + session_id_ +
                  " is already committed as revision " + std::to_string(committed_revision_));
  if (phase_ != Phase::AwaitingCommit)
    return refuse("commit from " + e.source + " refused: no solved session passed its gates (" +
                  phaseName(phase_) + ")");
  phase_ = Phase::Solving;  // until the commit answer
  Reply r;
  r.actions.push_back(act::Commit{session_id_});
  r.message = "committing session " + session_id_;
  return r;
}

Reply SessionMachine::onCommitted(const ev::Committed& e) {
  Reply r;
  committed_revision_ = e.revision;
  end(r, "committed",
      "session " + session_id_ + " committed as revision " + std::to_string(e.revision));
  return r;
}

Reply SessionMachine::onCommitFailed(const ev::CommitFailed& e) {
  Reply r;
  end(r, "failed",
      "session " + session_id_ + ": commit failed: " + e.reason +
          "; the committed extrinsics are unchanged");
  r.accepted = false;
  return r;
}

Reply SessionMachine::onAbort(const ev::Abort& e) {
  if (phase_ == Phase::Idle)
    return refuse("abort from " + e.source + " ignored: no session is running");
  Reply r;
  end(r, "aborted",
      std::string(check_ ? "check " : "session ") + session_id_ + " aborted by " + e.source +
          " at " + where() + "; the committed extrinsics are unchanged");
  return r;
}

Reply SessionMachine::onRetry(const ev::Retry& e) {
  if (phase_ != Phase::WaitingConfirm && phase_ != Phase::Capturing)
    return refuse("retry from " + e.source + " ignored: no placement to redo (" +
                  phaseName(phase_) + ")");
  Reply r;
  if (phase_ == Phase::Capturing) {
    ++serial_;  // the capture in flight is dropped when it answers
    r.actions.push_back(act::Discard{placement_, shot_});
    r.actions.push_back(
        act::Say{act::Say::Info, "capture of " + where() + " cancelled by " + e.source});
  } else if (!accepted_.empty()) {
    // Redo the last accepted shot.
    std::tie(placement_, shot_) = accepted_.back();
    accepted_.pop_back();
    accepted_views_.pop_back();
    r.actions.push_back(act::Discard{placement_, shot_});
    r.actions.push_back(
        act::Say{act::Say::Info, where() + " discarded by " + e.source + ": redo it"});
  }
  phase_ = Phase::WaitingConfirm;
  have_last_confirm_ = false;
  prompt(r);
  return r;
}

SessionStatus SessionMachine::status() const {
  SessionStatus s;
  s.phase = phase_;
  s.session_id = session_id_;
  s.check = check_;
  s.placements = static_cast<int>(plan_.size());
  s.placement = placement_;
  if (!plan_.empty()) {
    const auto& pl = plan_[static_cast<std::size_t>(placement_)];
    s.shots = static_cast<int>(pl.shots.size());
    s.shot = shot_;
    s.group = currentShot().group;
    s.expected_cameras = currentShot().cameras;
    s.prompt = replaceAll(replaceAll(pl.prompt, "{k}", std::to_string(placement_ + 1)), "{n}",
                          std::to_string(plan_.size()));
    s.free_view = pl.free_view;
    s.free_views = freeViewsOf(plan_);
    if (pl.isFreeView()) s.prompt = freeViewText();
  }
  s.last_views = last_views_;
  s.last_rejections = last_rejections_;
  std::map<std::string, int> views;
  for (const auto& c : cameras_) views[c] = 0;
  for (const auto& shot : accepted_views_)
    for (const auto& v : shot)
      if (v.found) ++views[v.camera];
  for (const auto& c : cameras_) s.accepted_views.emplace_back(c, views[c]);
  s.last_gates = gates_report_;
  s.last_message = last_message_;
  s.last_verdict = last_verdict_;
  return s;
}

guidance::CoverageReport SessionMachine::coverage() const {
  // Only what a shot still to come can follow: none after the plan's last shot, none in a check
  // (it solves nothing, so coverage does not matter to it).
  std::vector<std::string> to_come;
  const bool shooting = phase_ == Phase::WaitingConfirm || phase_ == Phase::Capturing;
  if (shooting && !check_)
    for (std::size_t p = static_cast<std::size_t>(placement_); p < plan_.size(); ++p)
      for (std::size_t s =
               p == static_cast<std::size_t>(placement_) ? static_cast<std::size_t>(shot_) : 0;
           s < plan_[p].shots.size(); ++s)
        for (const auto& c : plan_[p].shots[s].cameras)
          if (std::find(to_come.begin(), to_come.end(), c) == to_come.end()) to_come.push_back(c);
  return followableHints(coverageOf(guidance_.config, guidance_.frames, accepted_, accepted_views_),
                         to_come);
}

}  // namespace spancal::daemon
