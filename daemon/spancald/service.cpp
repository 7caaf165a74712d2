#include "daemon/spancald/service.hpp"

#include "spancal_version.hpp"

#include <poll.h>
#include <unistd.h>

#include <fstream>
#include <future>
#include <sstream>

#include <spdlog/spdlog.h>

#include "calib/core/error.hpp"
#include "daemon/common/check_run.hpp"
#include "daemon/common/input_role.hpp"
#include "daemon/common/session_report.hpp"
#include "daemon/spancald/request_schema.hpp"

namespace spancal::daemon {

namespace {

std::int64_t monotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

nlohmann::json viewsJson(const std::vector<ViewOutcome>& views) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& v : views)
    a.push_back(
        {{"camera", v.camera}, {"found", v.found}, {"points", v.points}, {"reason", v.reason}});
  return a;
}

nlohmann::json gatesJson(const GateReport& g) {
  nlohmann::json checks = nlohmann::json::array();
  for (const auto& c : g.checks)
    checks.push_back({{"gate", c.gate},
                      {"subject", c.subject},
                      {"value", c.value},
                      {"limit", c.limit},
                      {"pass", c.pass}});
  return {{"pass", g.pass}, {"failures", g.failures}, {"checks", checks}};
}

std::vector<std::string> cameraNames(const DaemonConfig& c) {
  std::vector<std::string> n;
  for (const auto& cam : c.cameras) n.push_back(cam.name);
  return n;
}

GuidanceSetup guidanceSetup(const DaemonConfig& c) {
  GuidanceSetup g{c.guidance, {}};
  for (const auto& cam : c.cameras)
    g.frames.push_back({cam.name, cam.intrinsics.width, cam.intrinsics.height});
  return g;
}

CommitStoreOptions storeOptions(const DaemonConfig& c) {
  return {c.output.dir, c.output.mode, c.output.gid, c.output.history};
}

}  // namespace

Service::Service(DaemonConfig config, ServiceParts parts)
    : config_(std::move(config)),
      parts_(std::move(parts)),
      lock_(parts_.instance_lock
                ? std::move(parts_.instance_lock)
                : std::make_unique<InstanceLock>(config_.output.dir, "output.dir")),
      store_(storeOptions(config_)),
      machine_(config_.plan, cameraNames(config_), config_.gates, config_.behaviour,
               guidanceSetup(config_)) {
  machine_.setCheckPlan(checkPlan(config_));
  if (!parts_.frames || !parts_.detector || !parts_.solver)
    throw InputError("service: frame source, detector and solver are all required");
  last_check_ = loadLastCheck(config_.sessions.dir);
  if (store_.staleRemoved() > 0)
    spdlog::warn("removed {} stale temporary file(s) from an interrupted commit in {}",
                 store_.staleRemoved(), config_.output.dir.string());
  for (const auto& line : store_.repairLog())
    spdlog::warn("{}: {}", config_.output.dir.string(), line);
  std::filesystem::create_directories(config_.sessions.dir);
  acquisition_ = std::make_unique<Worker>("acquisition");
  detection_ = std::make_unique<Worker>("detection");
  for (const auto& cam : config_.cameras)
    detectors_.push_back(std::make_unique<Worker>("detection " + cam.name));
  if (detectors_.empty()) detectors_.push_back(std::make_unique<Worker>("detection"));
  // Warm each detection thread with a blank frame of its camera's size: its working buffers
  // are then in place, and the operator's first shot is answered as fast as the others.
  for (std::size_t k = 0; k < config_.cameras.size() && parts_.detector; ++k) {
    const CameraIntrinsics& in = config_.cameras[k].intrinsics;
    if (in.width <= 0 || in.height <= 0) continue;
    detectors_[k]->post([this, name = config_.cameras[k].name, w = in.width, h = in.height] {
      (void)parts_.detector->detect(name, cv::Mat::zeros(h, w, CV_8UC1));
    });
  }
  solving_ = std::make_unique<Worker>("solver");
  control_ = std::make_unique<ControlServer>(
      config_.control,
      [this](const nlohmann::json& req, const PeerCredentials&) { return request(req); });
  if (parts_.gpio) gpio_thread_ = std::thread([this] { gpioLoop(); });
  refreshCommittedSigma();
  const auto cur = store_.currentOrNone();
  spdlog::info("spancald: {} cameras, method {}, {} placements; committed revision {}; control {}",
               config_.cameras.size(), methodName(config_.method), config_.plan.size(),
               cur ? std::to_string(cur->revision) : "none", config_.control.socket.string());
}

Service::~Service() {
  stopping_ = true;
  stop();
  stop_gpio_ = true;
  if (gpio_thread_.joinable()) gpio_thread_.join();
  control_.reset();  // no more requests
  // Downstream last: a capture in flight posts to detection_, whose job posts to detectors_,
  // so each worker is joined before the ones its jobs post to (a SIGTERM during a capture
  // crashed the process when detection_ went first).
  acquisition_.reset();
  detection_.reset();
  detectors_.clear();
  solving_.reset();
}

void Service::postJob(std::function<void()> job) { jobs_.post(std::move(job)); }

void Service::post(Event e) {
  postJob([this, e = std::move(e)]() mutable { handle(std::move(e)); });
}

nlohmann::json Service::request(const nlohmann::json& req) {
  if (stopping_) return {{"ok", false}, {"error", "spancald is stopping"}};
  auto promise = std::make_shared<std::promise<nlohmann::json>>();
  auto future = promise->get_future();
  postJob([this, req, promise] {
    try {
      promise->set_value(answer(req));
    } catch (const std::exception& e) {
      promise->set_value({{"ok", false}, {"error", e.what()}});
    }
  });
  if (future.wait_for(std::chrono::seconds(5)) != std::future_status::ready)
    return {{"ok", false}, {"error", "the service did not answer within 5 s"}};
  return future.get();
}

void Service::loopOnce(std::chrono::microseconds max_wait) { jobs_.runOne(max_wait); }

void Service::run(const std::atomic<bool>& stop) {
  notifier_.ready("idle; " + std::to_string(config_.cameras.size()) + " cameras");
  while (!stop.load()) {
    const auto wait = std::min<std::chrono::microseconds>(notifier_.watchdogIfDue(),
                                                          std::chrono::milliseconds(200));
    loopOnce(wait);
  }
  stopping_ = true;
  notifier_.stopping();
}

void Service::start() {
  stop_loop_ = false;
  stopping_ = false;
  loop_thread_ = std::thread([this] { run(stop_loop_); });
}

void Service::stop() {
  stop_loop_ = true;
  postJob([] {});  // wakes the loop
  if (loop_thread_.joinable()) loop_thread_.join();
}

void Service::publish(nlohmann::json event) {
  event["lamp"] = lamp_;  // what the operator sees on the panel as the event happens
  control_->broadcast(event);
}

void Service::handle(Event e) {
  events_.push_back(std::move(e));
  while (!events_.empty()) {
    Event ev = std::move(events_.front());
    events_.pop_front();
    const Reply r = machine_.handle(ev);
    for (const auto& a : r.actions) act(a);
  }
}

void Service::act(const Action& a) {
  std::visit([this](const auto& x) { on(x); }, a);
}

void Service::on(const act::Say& s) {
  const char* level = s.level == act::Say::Warn ? "warn" : "info";
  if (s.level == act::Say::Warn)
    spdlog::warn("{}", s.text);
  else
    spdlog::info("{}", s.text);
  notifier_.status(s.text.substr(0, 200));
  if (recorder_) recorder_->event({{"say", s.text}, {"level", level}});
  publish({{"event", "say"}, {"level", level}, {"text", s.text}});
}

void Service::on(const act::SetLamp& l) {
  const char* names[] = {"ready", "busy", "good", "bad"};
  lamp_ = names[static_cast<int>(l.lamp)];
  if (!parts_.gpio) return;
  const acquire::Lamp map[] = {acquire::Lamp::Ready, acquire::Lamp::Busy, acquire::Lamp::Good,
                               acquire::Lamp::Bad};
  parts_.gpio->show(map[static_cast<int>(l.lamp)]);
}

void Service::on(const act::Beep& b) {
  if (parts_.gpio && parts_.gpio->has_output("buzzer"))
    parts_.gpio->beep(std::chrono::milliseconds(b.ms));
}

void Service::on(const act::Capture& c) {
  // 1-based, as in status, shot events and the log (docs/daemon.md).
  nlohmann::json e{{"event", "capture"},
                   {"placement", c.placement + 1},
                   {"shot", c.shot + 1},
                   {"group", c.group}};
  if (c.free_view >= 0) e["free_view"] = c.free_view + 1;
  publish(e);
  // Acquisition takes the frame set; detection runs on its own worker, one task per camera,
  // and answers with ev::Detected.
  acquisition_->post([this, c] { captureAndDetect(c); });
}

void Service::on(const act::ShotJudged& j) {
  const nlohmann::json g = guidanceStatus();
  if (j.accepted) {
    std::string text;
    for (const auto& h : g["coverage_hints"])
      text += (text.empty() ? "" : "; ") + h.get<std::string>();
    if (!text.empty()) spdlog::info("coverage still missing: {}", text);
  }
  if (recorder_) recorder_->event({{"guidance", g}});
  publish({{"event", "shot"},
           {"placement", j.placement + 1},
           {"shot", j.shot + 1},
           {"accepted", j.accepted},
           {"message", j.message},
           {"views", viewsJson(j.views)},
           {"guidance", g}});
}

void Service::on(const act::Keep& k) {
  const auto it = pending_images_.find({k.placement, k.shot});
  if (it == pending_images_.end() || !recorder_) return;
  const auto& group = config_.plan[static_cast<std::size_t>(k.placement)]
                          .shots[static_cast<std::size_t>(k.shot)]
                          .group;
  // Each image is kept with what the detector found in it: the solve is handed these and does
  // not detect the session again.
  for (const auto& [img, view] : it->second)
    if (!img.image.empty())
      recorder_->keep(k.placement, k.shot, group, img.camera, img.image,
                      {view.found, view.reason, view.circles, view.T_cam_target}, k.free_view);
  pending_images_.erase(it);
}

void Service::on(const act::Discard& d) {
  pending_images_.erase({d.placement, d.shot});
  if (recorder_) recorder_->discard(d.placement, d.shot);
}

void Service::on(const act::Solve& s) {
  auto rec = recorder_;
  solving_->post([this, s, rec] {
    SolveOutcome o;
    try {
      const Session session = rec->write();
      o = parts_.solver->solve(session, rec->detections());
      if (o.ok && o.result) writeRecord(session, *o.result);
    } catch (const std::exception& e) {
      o.error = std::string("cannot record the session: ") + e.what();
    }
    post(ev::Solved{s.job, o});
  });
}

void Service::on(const act::Check& c) {
  // Off the service thread, as a solve: detection of every view and the rig check against the
  // committed file, which is only read (check_run.hpp).
  auto rec = recorder_;
  const auto cur = store_.currentOrNone();
  const int revision = cur ? cur->revision : 0;
  solving_->post([this, c, rec, revision] {
    CheckRun run;
    try {
      run = runCheckSession(rec->write(), store_.revisionDir(revision), revision, config_.check);
    } catch (const std::exception& e) {
      run.error = run.summary = std::string("cannot record the session: ") + e.what();
    }
    postJob([this, c, run] {
      last_check_ = run.status;
      saveLastCheck(config_.sessions.dir, last_check_);
      handle(ev::Checked{c.job, run.ok, run.verdict, run.summary});
    });
  });
}

void Service::on(const act::Commit& c) {
  try {
    // The session's own record, or nothing: a revision never lacks its result record.
    if (!recorder_ || recorder_->dir().filename() != c.session_id)
      throw InputError("commit refused: session " + c.session_id + " has no folder to read");
    const CommitRecord r =
        store_.commit(recordToCommit(recorder_->dir(), machine_.lastSolve()->solution));
    for (const auto& note : store_.lastCommitNotes())
      spdlog::warn("revision {}: {}", r.revision, note);
    refreshCommittedSigma();
    events_.push_back(ev::Committed{r.revision});
  } catch (const std::exception& e) {
    events_.push_back(ev::CommitFailed{e.what()});
  }
}

void Service::on(const act::SessionEnded& e) {
  const auto cur = store_.currentOrNone();
  nlohmann::json result{{"session_id", e.session_id},
                        {"outcome", e.outcome},
                        {"message", machine_.status().last_message},
                        {"committed_revision", cur ? cur->revision : 0},
                        {"spancal_version", kVersion}};
  if (const auto g = machine_.status().last_gates) result["gates"] = gatesJson(*g);
  if (last_check_.is_object() && last_check_.value("session_id", "") == e.session_id)
    result["check"] = last_check_;
  if (recorder_) {
    try {
      recorder_->event({{"ended", e.outcome}});
      recorder_->result(result);
    } catch (const std::exception& x) {
      spdlog::warn("session {}: cannot write result.json: {}", e.session_id, x.what());
    }
  }
  writeReport(e.session_id, e.outcome == "committed", cur ? cur->revision : 0);
  recorder_.reset();
  pending_images_.clear();
  const int removed =
      pruneSessions(config_.sessions.dir, config_.sessions.keep, config_.output.dir);
  if (removed > 0)
    spdlog::info("removed {} old session(s) (keep {})", removed, config_.sessions.keep);
  result["event"] = "ended";
  publish(result);
}

// The solve's result record next to the session record (calib/io/result_record.hpp): what
// `spancal report` reads instead of solving again. One that cannot be written is logged; it
// never changes the outcome.
void Service::writeRecord(const Session& session, const CalibrationResult& result) const {
  try {
    writeSolveRecord(session, result, config_.gates, "spancald [gates]");
  } catch (const std::exception& x) {
    spdlog::warn("session {}: cannot write {}: {}", session.id, kResultRecordFile, x.what());
  }
}

// A solve waiting for `commit` is reviewed first: its report is written now, and status names
// it once it is there (docs/daemon.md). After the commit it is written again, then naming the
// committed revision.
void Service::on(const act::Review& r) {
  const auto cur = store_.currentOrNone();
  writeReport(r.session_id, false, cur ? cur->revision : 0);
}

// Every solved session gets its report (docs/report.md), built from the solve's own result
// off the service thread. A report that cannot be written is logged; it never changes the
// outcome.
void Service::writeReport(const std::string& session_id, bool committed_now,
                          int committed_revision) {
  const SolveOutcome* solved = machine_.lastSolve();
  if (!recorder_ || !solved || !solved->ok) return;
  const std::filesystem::path dir = recorder_->dir();
  report_ = {session_id, (dir / "report.html").string(), "writing", "", report_.write + 1};
  if (!solved->result) {
    spdlog::warn("session {}: no report: the solver returned no result to build it from",
                 session_id);
    report_.state = "failed", report_.error = "the solver returned no result to build it from";
    return;
  }
  SessionReportOptions ro;
  ro.gates = config_.gates;
  ro.gates_source = "spancald [gates]";
  // The diff is against what was committed before this session.
  const int before = committed_now ? committed_revision - 1 : committed_revision;
  if (before > 0) ro.previous = store_.revisionDir(before);
  solving_->post([this, dir, ro, id = session_id, write = report_.write, result = solved->result] {
    std::string error;
    try {
      writeSessionReport(loadSession(dir), *result, ro);
      spdlog::info("session {}: report {}", id, (dir / "report.html").string());
    } catch (const std::exception& x) {
      error = x.what();
      spdlog::warn("session {}: no report: {}", id, error);
    }
    // Status learns of it on the service thread; a later write of the same report (after the
    // commit) is newer and decides.
    postJob([this, id, write, error] {
      if (report_.session_id != id || report_.write != write) return;
      report_.state = error.empty() ? "written" : "failed";
      report_.error = error;
      if (error.empty() && machine_.phase() == Phase::AwaitingCommit)
        act(act::Say{act::Say::Info, "session " + id + ": report " + report_.path +
                                         "; review it, then `spancal commit`"});
    });
  });
}

namespace {

// Every camera of the shot without an image, for the same reason.
std::vector<CapturedImage> failedCapture(const act::Capture& c, const std::string& why) {
  std::vector<CapturedImage> out;
  for (const auto& cam : c.cameras) out.push_back({cam, {}, why});
  return out;
}

std::string describe(std::exception_ptr e) {
  try {
    std::rethrow_exception(e);
  } catch (const std::exception& x) {
    return x.what();
  } catch (...) {
    return "unknown exception";
  }
}

}  // namespace

// On the acquisition worker. Whatever throws — the trigger, the frame source, a detector —
// the shot is answered: every camera's view carries the reason, ev::Detected arrives and the
// machine rejects the shot (same shot again), never a session stuck in "capturing".
void Service::captureAndDetect(const act::Capture& c) {
  std::shared_ptr<std::vector<CapturedImage>> images;
  try {
    images = std::make_shared<std::vector<CapturedImage>>(parts_.frames->capture(c));
  } catch (...) {
    const std::string why = "capture failed: " + describe(std::current_exception());
    spdlog::error("placement {} shot {}: {}", c.placement + 1, c.shot + 1, why);
    images = std::make_shared<std::vector<CapturedImage>>(failedCapture(c, why));
  }
  detection_->post([this, c, images] {
    ev::Detected d{c.serial, {}};
    try {
      std::vector<std::future<ViewOutcome>> tasks;
      std::size_t k = 0;
      for (std::size_t i = 0; i < images->size(); ++i) {
        const CapturedImage& img = (*images)[i];
        if (!img.missing.empty() || img.image.empty()) continue;
        auto done = std::make_shared<std::promise<ViewOutcome>>();
        tasks.push_back(done->get_future());
        // The task holds the images itself: it may outlive this job if the job fails.
        detectors_[k++ % detectors_.size()]->post([this, images, i, done] {
          try {
            const CapturedImage& mine = (*images)[i];
            done->set_value(parts_.detector->detect(mine.camera, mine.image));
          } catch (...) {
            done->set_exception(std::current_exception());
          }
        });
      }
      std::size_t t = 0;
      for (const auto& img : *images) {
        if (!img.missing.empty() || img.image.empty()) {
          d.views.push_back({img.camera, false, 0, img.missing.empty() ? "no image" : img.missing});
          continue;
        }
        try {
          d.views.push_back(tasks[t++].get());
        } catch (...) {
          const std::string why = "detection failed: " + describe(std::current_exception());
          spdlog::error("camera {}: {}", img.camera, why);
          d.views.push_back({img.camera, false, 0, why});
        }
      }
    } catch (...) {
      const std::string why = "detection failed: " + describe(std::current_exception());
      d.views.clear();
      for (const auto& cam : c.cameras) d.views.push_back({cam, false, 0, why});
    }
    postJob([this, c, images, d]() mutable {
      // A stale result (the shot was aborted or redone meanwhile) is not kept.
      if (c.serial == machine_.captureInFlight()) {
        auto& pending = pending_images_[{c.placement, c.shot}];
        pending.clear();
        for (const auto& img : *images) {
          ViewOutcome view{img.camera, false, 0, "not detected"};
          for (const auto& v : d.views)
            if (v.camera == img.camera) view = v;
          pending.emplace_back(img, std::move(view));
        }
      }
      handle(std::move(d));
    });
  });
}

Reply Service::startSession(const std::string& source, bool check) {
  if (check && machine_.phase() == Phase::Idle) {
    std::string why;
    if (!store_.currentOrNone()) why = "nothing is committed yet: calibrate first";
    if (!why.empty()) {
      Reply refused;
      refused.accepted = false;
      refused.message = "check refused (from " + source + "): " + why;
      act(act::Say{act::Say::Warn, refused.message});
      return refused;
    }
  }
  ev::Start start{source, "", parts_.frames->unavailable(), check};
  if (machine_.phase() == Phase::Idle) start.session_id = newSessionId(config_.sessions.dir);
  Reply r = machine_.handle(start);
  if (r.accepted) {
    // The record exists only for a session that started (a refused start leaves no folder).
    try {
      recorder_ = std::make_shared<SessionRecorder>(config_, start.session_id);
    } catch (const std::exception& e) {
      for (const auto& a : r.actions) act(a);
      const Reply aborted = machine_.handle(ev::Abort{"the service"});
      for (const auto& a : aborted.actions) act(a);
      Reply refused;
      refused.accepted = false;
      refused.message = std::string("start failed: ") + e.what();
      spdlog::error("{}", refused.message);
      return refused;
    }
  }
  for (const auto& a : r.actions) act(a);
  return r;
}

void Service::drainEvents() {
  // Events raised by actions (commit answers) are processed before answering.
  while (!events_.empty()) {
    Event next = std::move(events_.front());
    events_.pop_front();
    handle(std::move(next));
  }
}

nlohmann::json Service::answer(const nlohmann::json& req) {
  // The schema first: nothing below sees a key or a value it does not expect.
  if (const auto refused = checkRequest(req)) return {{"ok", false}, {"error", *refused}};
  const std::string cmd = req["cmd"];
  auto reply = [&](const Reply& r) {
    return nlohmann::json{{"ok", r.accepted}, {"message", r.message}, {"status", statusJson()}};
  };
  auto run = [&](Event e) {
    // Handle now, on this (the service) thread, and answer with the machine's reply.
    const Reply r = machine_.handle(e);
    for (const auto& a : r.actions) act(a);
    drainEvents();
    return reply(r);
  };
  if (cmd == "ping") return {{"ok", true}};
  if (cmd == "status") return {{"ok", true}, {"status", statusJson()}};
  if (cmd == "start") {
    const Reply r = startSession("client");
    drainEvents();
    return reply(r);
  }
  if (cmd == "check") {
    const Reply r = startSession("client", true);
    drainEvents();
    return reply(r);
  }
  if (cmd == "confirm") return run(ev::Confirm{"client", monotonicNs()});
  if (cmd == "abort") return run(ev::Abort{"client"});
  if (cmd == "retry") return run(ev::Retry{"client"});
  if (cmd == "commit") return run(ev::CommitRequest{"client"});
  if (cmd == "history") return {{"ok", true}, {"history", historyJson(store_)}};
  if (cmd == "export") return exportJson(requestString(req, "format"));
  // "watch" is the control server's (it turns the connection into a subscriber).
  return {{"ok", false}, {"error", "'" + cmd + "' is answered by the control socket only"}};
}

void Service::gpioLoop() {
  auto& g = *parts_.gpio;
  while (!stop_gpio_.load()) {
    pollfd p{g.event_fd(), POLLIN, 0};
    if (::poll(&p, 1, 200) <= 0) continue;
    while (auto e = g.next_event()) {
      if (!e->active) continue;  // releases carry no meaning here
      spdlog::info("input {} pressed", e->role);
      const auto role = parseInputRole(e->role);  // the config admitted only known roles
      if (!role) continue;
      switch (role->kind) {
        case InputRole::Kind::Start:
          postJob([this] {
            startSession("the start input");
            drainEvents();
          });
          break;
        case InputRole::Kind::Check:
          postJob([this] {
            startSession("the check input", true);
            drainEvents();
          });
          break;
        case InputRole::Kind::Abort:
          post(ev::Abort{"the abort input"});
          break;
        case InputRole::Kind::Retry:
          post(ev::Retry{"the retry input"});
          break;
        case InputRole::Kind::Confirm:
        case InputRole::Kind::Seated:
          post(ev::Confirm{e->role, e->time_ns, role->group});
          break;
      }
    }
  }
}

}  // namespace spancal::daemon
