#pragma once
// A running spancald service for end-to-end tests: its configuration, the pipe GPIO backend
// (edges injected as a foot switch would make them), a control-socket client and helpers that
// script a session the way an operator would.
#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <mutex>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "acquire/clock.hpp"
#include "acquire/gpio_controller.hpp"
#include "acquire/gpio_pipe_backend.hpp"
#include "control_client.hpp"
#include "daemon/spancald/service.hpp"

namespace spancal::testing {

using nlohmann::json;

// Serves the images of a session on disk as frame sets (placement k of the plan is placement k
// of the session); `lose`/`restore` a camera to make it deliver nothing.
class SessionFrames : public daemon::FrameSource {
 public:
  explicit SessionFrames(Session s) : s_(std::move(s)) {}
  std::vector<daemon::CapturedImage> capture(const daemon::act::Capture& shot) override {
    std::vector<daemon::CapturedImage> out;
    const auto& p = s_.placements[static_cast<std::size_t>(shot.placement) % s_.placements.size()];
    const std::set<std::string> lost = lostNow();
    for (const auto& cam : shot.cameras) {
      daemon::CapturedImage img{cam, {}, {}};
      if (lost.count(cam)) img.missing = "camera lost (control-lost)";
      for (const auto& v : p.views)
        if (v.camera == cam && img.missing.empty()) img.image = loadViewImage(s_, v);
      if (img.image.empty() && img.missing.empty()) img.missing = "no frame";
      out.push_back(img);
    }
    return out;
  }
  std::map<std::string, std::string> unavailable() const override {
    std::map<std::string, std::string> m;
    for (const auto& c : lostNow()) m[c] = "lost";
    return m;
  }
  void lose(const std::string& cam) {
    std::lock_guard lock(mutex_);
    lost_.insert(cam);
  }
  void restore() {
    std::lock_guard lock(mutex_);
    lost_.clear();
  }

 private:
  std::set<std::string> lostNow() const {
    std::lock_guard lock(mutex_);
    return lost_;
  }
  Session s_;
  mutable std::mutex mutex_;  // capture runs on the acquisition worker
  std::set<std::string> lost_;
};

inline bool waitFor(const std::function<bool()>& pred, std::chrono::milliseconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

// The service with the pipe GPIO backend; `before_start` runs on the configuration before the
// service opens its store (e.g. to commit a calibration the test then protects).
struct Running {
  daemon::DaemonConfig config;
  acquire::PipeGpioBackend* pipe = nullptr;
  std::unique_ptr<acquire::GpioController> gpio;
  std::unique_ptr<daemon::Service> service;
  std::int64_t last_press_ns = 0;

  Running(daemon::DaemonConfig cfg, daemon::ServiceParts parts) : config(std::move(cfg)) {
    auto backend = std::make_unique<acquire::PipeGpioBackend>(config.gpio);
    pipe = backend.get();
    gpio = std::make_unique<acquire::GpioController>(config.gpio, std::move(backend));
    parts.gpio = gpio.get();
    service = std::make_unique<daemon::Service>(config, std::move(parts));
    service->start();
  }
  ~Running() { service.reset(); }

  // One press and release of an input, as a person makes it: each edge carries the time it
  // happened (as the kernel stamps real edges) and the next edge comes only after the
  // controller has settled the previous one. A release followed within the debounce time by
  // a new press is one contact bounce to the debouncer, rightly, so a script that does not
  // wait for the release to settle loses its next press (what kept the lost-camera test red).
  void press(const std::string& role = "foot_switch") {
    // A person does not press twice within the service's bounce hold-off either.
    const std::int64_t gap = 2 * std::chrono::nanoseconds(config.behaviour.confirm_holdoff).count();
    while (acquire::monotonic_ns() - last_press_ns < gap)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    last_press_ns = acquire::monotonic_ns();
    pipe->inject(role, true, last_press_ns);
    EXPECT_TRUE(waitFor([&] { return gpio->input_active(role); }, std::chrono::seconds(10)))
        << role << " press never settled";
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    pipe->inject(role, false, acquire::monotonic_ns());
    EXPECT_TRUE(waitFor([&] { return !gpio->input_active(role); }, std::chrono::seconds(10)))
        << role << " release never settled";
  }
};

inline json request(ControlClient& c, const std::string& line) {
  const auto a = c.request(line, 10000);
  EXPECT_TRUE(a.has_value()) << line;
  return a ? json::parse(*a) : json();
}

// The status object of an answer, or null if the answer carries none: the service answers
// {"ok":false,"error":"the service did not answer within 5 s"} while its own thread is busy
// (a solve or commit on a loaded machine), and that is no status to read fields from.
inline json statusOf(const json& answer) {
  if (answer.is_object() && answer.contains("status") && answer["status"].is_object())
    return answer["status"];
  return json();
}

// Waits until status satisfies `pred` (status polled through the socket: the service must
// answer while it captures and solves). `pred` sees status objects only; an answer without
// one is waited past, and named in the failure if nothing else came. Returns the last status
// (null if none came).
inline json waitStatus(ControlClient& c, const std::function<bool(const json&)>& pred,
                       int seconds = 30) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  json s, last;
  while (std::chrono::steady_clock::now() < end) {
    const auto a = c.request(R"({"cmd":"status"})", 10000);
    last = a ? json::parse(*a, nullptr, false) : json("(no answer within 10 s)");
    if (const json now = statusOf(last); now.is_object()) {
      s = now;
      if (pred(s)) return s;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ADD_FAILURE() << "timed out after " << seconds << " s; last status " << s.dump()
                << "; last answer " << last.dump();
  return s;
}

// The status now (a status object, waiting past answers that carry none; see statusOf).
inline json currentStatus(ControlClient& c, int seconds = 30) {
  return waitStatus(
      c, [](const json&) { return true; }, seconds);
}

// Called before each confirm with the status that asks for it (placement and group to show).
using BeforeConfirm = std::function<void(const json& status)>;

// Confirms every shot with the foot switch until the session leaves the capture phases.
// Returns the number of confirms; a rejected shot is a test failure.
inline int runPlan(Running& r, ControlClient& c, const BeforeConfirm& before = {}) {
  int confirms = 0;
  for (int guard = 0; guard < 200; ++guard) {
    json s = waitStatus(c, [](const json& j) { return j["phase"] != "capturing"; });
    if (!s.is_object() || s["phase"] != "waiting-confirm") return confirms;
    const std::string before_msg = s.value("message", "");
    if (before) before(s);
    r.press();
    ++confirms;
    const json after = waitStatus(
        c,
        [&](const json& j) {
          return j["phase"] != "waiting-confirm" || j["message"] != before_msg;
        },
        30);
    if (after.is_object() && after.value("message", "").find("rejected") != std::string::npos) {
      ADD_FAILURE() << "shot rejected: " << after["message"];
      return confirms;
    }
  }
  ADD_FAILURE() << "the plan never completed";
  return confirms;
}

}  // namespace spancal::testing
