#pragma once
// spancald's core: the session machine on one service thread, fed by the control socket, the
// GPIO inputs and its workers, and carrying out the machine's actions.
//
// Threads: the service thread owns the SessionMachine, the CommitStore and the session
// recorder, and never waits on a device or a computation; acquisition (frame sets), detection
// (one task per camera, never on the acquisition thread) and solving each run on their own
// worker and answer with events. So the service stays responsive — status, abort — while a
// frame set is taken or a session is solved. The control socket and the GPIO poll loop post
// events; their answers come back through a future.
#include <atomic>
#include <deque>
#include <map>
#include <memory>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "acquire/gpio_controller.hpp"
#include "daemon/common/commit_store.hpp"
#include "daemon/common/config.hpp"
#include "daemon/common/instance_lock.hpp"
#include "daemon/spancald/control_server.hpp"
#include "daemon/spancald/notify.hpp"
#include "daemon/spancald/seams.hpp"
#include "daemon/spancald/session_machine.hpp"
#include "daemon/spancald/session_recorder.hpp"
#include "daemon/spancald/worker.hpp"

namespace spancal::daemon {

struct ServiceParts {
  std::unique_ptr<FrameSource> frames;
  std::unique_ptr<TargetDetector> detector;
  std::unique_ptr<SessionSolver> solver;
  acquire::GpioController* gpio = nullptr;  // optional; not owned
  // The output folder's lock, when the caller took it before opening the cameras (main: a
  // second instance is refused before it touches a camera); otherwise the service takes it.
  std::unique_ptr<InstanceLock> instance_lock;
};

class Service {
 public:
  // Takes the output folder's lock (instance_lock.hpp), opens the commit store (cleans stale
  // temporaries, repairs) and the control socket. Throws InputError naming what cannot be used
  // (another instance holding the folder or answering on the socket included).
  Service(DaemonConfig config, ServiceParts parts);
  ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  // Runs the service loop on the calling thread until `stop`; sends READY, STATUS and the
  // watchdog pings.
  void run(const std::atomic<bool>& stop);
  // The same loop on a thread of its own (tests, demo).
  void start();
  void stop();

  // What a control client gets for a request (thread-safe; waits for the service thread).
  nlohmann::json request(const nlohmann::json& req);
  // Posts an event as if it came from an input (thread-safe).
  void post(Event e);

  const CommitStore& store() const { return store_; }
  const DaemonConfig& config() const { return config_; }
  ControlServer& control() { return *control_; }

 private:
  void postJob(std::function<void()> job);
  void loopOnce(std::chrono::microseconds max_wait);
  void handle(Event e);
  // Starts a session (refused with the reason, e.g. a camera unavailable); creates its record.
  // `check`: a check session (docs/check.md), refused while nothing is committed.
  Reply startSession(const std::string& source, bool check = false);
  void drainEvents();
  void captureAndDetect(const act::Capture& c);  // acquisition worker
  // The machine's actions, one handler each (on the service thread).
  void act(const Action& a);
  void on(const act::Say& a);
  void on(const act::SetLamp& a);
  void on(const act::Beep& a);
  void on(const act::Capture& a);
  void on(const act::ShotJudged& a);
  void on(const act::Keep& a);
  void on(const act::Discard& a);
  void on(const act::Solve& a);
  void on(const act::Commit& a);
  void on(const act::SessionEnded& a);
  void on(const act::Check& a);
  void writeRecord(const Session& session, const CalibrationResult& result) const;
  void on(const act::Review& a);
  // The session's report.html from the last solve, off the service thread; `committed_now`: the
  // session has just committed `committed_revision` (the diff is against the one before).
  void writeReport(const std::string& session_id, bool committed_now, int committed_revision);
  void refreshCommittedSigma();
  nlohmann::json answer(const nlohmann::json& req);
  nlohmann::json statusJson() const;
  nlohmann::json guidanceStatus() const;  // last shot's verdict and the coverage hints (machine's)
  nlohmann::json exportJson(const std::string& format) const;
  void gpioLoop();
  void publish(nlohmann::json event);

  DaemonConfig config_;
  ServiceParts parts_;
  // Before the store: a second instance must not repair or commit beside the first.
  std::unique_ptr<InstanceLock> lock_;
  CommitStore store_;
  SessionMachine machine_;
  SystemdNotifier notifier_;
  std::shared_ptr<SessionRecorder> recorder_;  // the running session
  nlohmann::json last_check_;                  // the last check's answer (status)
  std::string lamp_ = "off";  // the lamp the session shows, wired or not (status, events)
  // The last solved session's report as `status` shows it: path, "writing", "written" or
  // "failed" (with the reason), of session `session_id`.
  struct ReportState {
    std::string session_id, path, state, error;
    int write = 0;  // which write; a write's answer counts only if none was started after it
  } report_;
  // Each camera's 1σ (cameraSigma) of the committed revision `committed_sigma_revision_`, read
  // once per commit rather than on every status request; a string: why it cannot be read.
  int committed_sigma_revision_ = 0;
  nlohmann::json committed_sigma_;
  // Each shot's images with what the detector found in them, by (placement, shot), until the
  // machine keeps or discards them.
  std::map<std::pair<int, int>, std::vector<std::pair<CapturedImage, ViewOutcome>>> pending_images_;

  JobQueue jobs_{"service"};  // run by the service thread (run())
  std::deque<Event> events_;  // raised while handling, processed before the next job

  std::unique_ptr<Worker> acquisition_, detection_, solving_;
  // One persistent thread per camera for its detection: threads that live keep their working
  // buffers (a new thread per image page-faulted ~30 MB of fresh memory per camera and shot).
  std::vector<std::unique_ptr<Worker>> detectors_;
  std::unique_ptr<ControlServer> control_;
  std::atomic<bool> stop_gpio_{false};
  std::thread gpio_thread_;
  std::atomic<bool> stop_loop_{false};
  // Set once run() returned: a request then is answered at once, not after 5 s of waiting for
  // a loop that will not run it (a client polling status kept a stopping service alive).
  std::atomic<bool> stopping_{false};
  std::thread loop_thread_;
};

// Each non-base camera's 1σ (cameraSigma, docs/conventions.md) as status shows it:
// [{"name", "sigma_translation_mm", "sigma_rotation_arcsec", "intrinsics": refined | given}].
nlohmann::json cameraSigmaJson(const ExtrinsicsSolution& s);

// Kalibr-style camchain YAML of a committed result's solution: camN with the intrinsics the
// extrinsics were solved with, distortion, resolution and T_cn_cnm1 (camera n-1 into camera n).
std::string kalibrCamchain(const ExtrinsicsSolution& s);

// `history`: every revision, newest first, as its result record says — session, method, commit
// and solve dates, each camera's 1σ (cameraSigma) and intrinsics source; a revision without a
// record ("record": false, "note") or that does not verify ("error") is listed as such.
nlohmann::json historyJson(const CommitStore& store);

}  // namespace spancal::daemon
