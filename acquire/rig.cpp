#include "acquire/rig.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "acquire/clock.hpp"
#include "acquire/errors.hpp"

namespace spancal::acquire {

CameraRig::CameraRig(RigConfig config, std::vector<CameraOpener> openers)
    : config_(std::move(config)),
      assembler_(int(config_.cameras.size()), config_.sets,
                 config_.trigger.mode == TriggerMode::FreeRunning),
      out_(std::size_t(std::max(1, config_.set_queue_depth))) {
  if (config_.cameras.empty()) throw ConfigError("rig: no cameras configured");
  if (config_.trigger.mode == TriggerMode::Hardware && !config_.hardware_pulse) {
    throw ConfigError("rig: hardware trigger mode needs a trigger output (hardware_pulse)");
  }
  for (std::size_t i = 0; i < config_.cameras.size(); ++i) {
    CameraOpener op = i < openers.size() ? openers[i] : CameraOpener{};
    cams_.push_back(std::make_unique<Camera>(int(i), config_.cameras[i], std::move(op)));
    cams_.back()->set_notify([this] { wake(); });
    slots_.push_back(std::make_unique<Slot>());
  }
  if (config_.trigger.mode == TriggerMode::Action) {
    action_ =
        std::make_unique<ActionCommandSender>(config_.action_destinations, config_.action_port);
  }
  counters_.cameras.resize(cams_.size());
  counters_.available.resize(cams_.size());
}

CameraRig::~CameraRig() { stop(); }

void CameraRig::start() {
  for (std::size_t i = 0; i < cams_.size(); ++i) {
    std::lock_guard lock(slots_[i]->mutex);
    cams_[i]->open(config_.trigger);
    cams_[i]->start();
    slots_[i]->available_since_ns = realtime_ns();
    slots_[i]->available = true;
  }
  {
    std::lock_guard lock(mutex_);
    running_ = true;
  }
  worker_ = std::thread([this] { worker_loop(); });
  reconnector_ = std::thread([this] { reconnect_loop(); });
  spdlog::info("rig: {} cameras started, trigger {}", cams_.size(),
               to_string(config_.trigger.mode));
}

void CameraRig::stop() {
  {
    std::lock_guard lock(mutex_);
    if (!running_ && !worker_.joinable()) return;
    running_ = false;
    woken_ = true;
  }
  cv_.notify_all();
  { std::lock_guard lock(reconnect_mutex_); }
  reconnect_cv_.notify_all();
  if (worker_.joinable()) worker_.join();
  if (reconnector_.joinable()) reconnector_.join();
  // Frames still held here keep their streams and devices alive: let them go before the
  // cameras close, so each device is released while it can still be told so.
  assembler_.clear();
  while (out_.try_pop()) {
  }
  for (std::size_t i = 0; i < cams_.size(); ++i) {
    std::lock_guard lock(slots_[i]->mutex);
    cams_[i]->close();
    slots_[i]->available = false;
  }
  while (out_.try_pop()) {
  }
}

void CameraRig::wake() {
  {
    std::lock_guard lock(mutex_);
    woken_ = true;
  }
  cv_.notify_one();
}

TriggerReport CameraRig::trigger() {
  if (config_.trigger.mode == TriggerMode::FreeRunning) {
    throw ConfigError("rig: free-running cameras are not triggered; sets form on their own");
  }
  TriggerReport r;
  {
    std::lock_guard lock(mutex_);
    if (!running_) throw DeviceError("rig: trigger() before start()");
    r.sequence = next_sequence_++;
  }
  // Queue the trigger before firing it: no frame of this trigger can reach the worker first.
  r.time_ns = realtime_ns();
  std::vector<int> fired;
  for (std::size_t i = 0; i < cams_.size(); ++i) {
    if (!slots_[i]->available)
      r.skipped.push_back(int(i));
    else
      fired.push_back(int(i));
  }
  {
    std::lock_guard lock(mutex_);
    trigger_inbox_.push_back(r);
  }
  switch (config_.trigger.mode) {
    case TriggerMode::Software: {
      std::int64_t first = 0, last = 0;
      for (int i : fired) {
        auto& slot = *slots_[std::size_t(i)];
        std::lock_guard lock(slot.mutex);
        if (!slot.available) {  // lost between the check above and now
          r.skipped.push_back(i);
          continue;
        }
        try {
          cams_[std::size_t(i)]->software_trigger();
        } catch (const DeviceError& e) {
          spdlog::error("rig: {}", e.what());
          slot.trigger_failed = true;  // the worker declares it lost
          r.skipped.push_back(i);
          continue;
        }
        const std::int64_t t = realtime_ns();
        if (first == 0) first = t;
        last = t;
      }
      r.skew_ns = last - first;
      break;
    }
    case TriggerMode::Action: {
      ActionCommand cmd;
      cmd.device_key = config_.trigger.action_device_key;
      cmd.group_key = config_.trigger.action_group_key;
      cmd.group_mask = config_.trigger.action_group_mask;
      action_->send(cmd);
      break;
    }
    case TriggerMode::Hardware:
      config_.hardware_pulse();
      break;
    case TriggerMode::FreeRunning:
      break;
  }
  {
    std::lock_guard lock(mutex_);
    for (auto& t : trigger_inbox_) {
      if (t.sequence == r.sequence) {
        t.skew_ns = r.skew_ns;
        t.skipped = r.skipped;
      }
    }
    counters_.triggers++;
    counters_.max_skew_ns = std::max(counters_.max_skew_ns, r.skew_ns);
    skew_sum_ += double(r.skew_ns);
    counters_.mean_skew_ns = skew_sum_ / double(counters_.triggers);
    woken_ = true;
  }
  cv_.notify_one();
  return r;
}

std::optional<FrameSet> CameraRig::next_set(std::chrono::nanoseconds timeout) {
  return out_.pop(timeout);
}

void CameraRig::declare_lost(int i, const std::string& reason) {
  auto& slot = *slots_[std::size_t(i)];
  if (!slot.available.exchange(false)) return;
  spdlog::error("rig: camera {} lost: {}; reconnecting", cams_[std::size_t(i)]->label(), reason);
  {
    std::lock_guard lock(reconnect_mutex_);
    slot.lost_reason = reason;
    slot.reconnect_wanted = true;
  }
  reconnect_cv_.notify_all();
}

void CameraRig::worker_loop() {
  const int n = int(cams_.size());
  for (;;) {
    std::vector<TriggerReport> triggers;
    {
      std::unique_lock lock(mutex_);
      const std::int64_t deadline = assembler_.next_deadline_ns();
      const auto pred = [&] { return woken_ || !running_; };
      if (deadline == std::numeric_limits<std::int64_t>::max()) {
        cv_.wait_for(lock, std::chrono::milliseconds(100), pred);
      } else {
        const std::int64_t wait = std::max<std::int64_t>(0, deadline - realtime_ns());
        cv_.wait_for(lock, std::chrono::nanoseconds(wait), pred);
      }
      if (!running_) return;
      woken_ = false;
      triggers.swap(trigger_inbox_);
    }
    for (const auto& t : triggers) {
      assembler_.add_trigger(t.sequence, t.time_ns, t.skew_ns);
      for (int i : t.skipped) {
        assembler_.mark_not_triggered(t.sequence, i,
                                      "camera " + cams_[std::size_t(i)]->label() +
                                          " not triggered (lost, or its trigger failed)");
      }
    }
    for (int i = 0; i < n; ++i) {
      auto& cam = *cams_[std::size_t(i)];
      while (auto f = cam.try_pop()) assembler_.add_frame(std::move(*f));
      if (cam.control_lost()) declare_lost(i, "control lost (no heartbeat answer)");
      if (slots_[std::size_t(i)]->trigger_failed.exchange(false)) {
        declare_lost(i, "software trigger not acknowledged");
      }
      if (!slots_[std::size_t(i)]->available) {
        assembler_.mark_camera_unavailable(
            i, "camera " + cam.label() + " lost: " + slots_[std::size_t(i)]->lost_reason);
      }
    }
    for (auto& s : assembler_.collect(realtime_ns())) {
      for (int i = 0; i < n; ++i) {
        auto& slot = *slots_[std::size_t(i)];
        if (!slot.available || s.trigger_time_ns < slot.available_since_ns) continue;
        if (s.frames[std::size_t(i)].valid()) {
          slot.consecutive_misses = 0;
        } else if (++slot.consecutive_misses >= config_.reconnect.missed_sets_before_lost) {
          declare_lost(i, "no frame for " + std::to_string(slot.consecutive_misses) +
                              " consecutive triggers");
          slot.consecutive_misses = 0;
        }
      }
      if (!s.complete) {
        std::string what;
        for (const auto& m : s.missing)
          what += " [" + cams_[std::size_t(m.camera)]->label() + ": " + m.reason + "]";
        spdlog::warn("rig: set {} incomplete:{}", s.sequence, what);
      }
      std::lock_guard lock(mutex_);
      (s.complete ? counters_.sets_complete : counters_.sets_incomplete)++;
      if (out_.push(std::move(s))) counters_.sets_dropped++;
    }
    std::lock_guard lock(mutex_);
    counters_.unmatched_frames = assembler_.unmatched_frames();
  }
}

void CameraRig::reconnect_loop() {
  for (;;) {
    int target = -1;
    {
      std::unique_lock lock(reconnect_mutex_);
      reconnect_cv_.wait(lock, [&] {
        std::lock_guard l2(mutex_);
        if (!running_) return true;
        for (const auto& s : slots_) {
          if (s->reconnect_wanted) return true;
        }
        return false;
      });
      {
        std::lock_guard l2(mutex_);
        if (!running_) return;
      }
      for (std::size_t i = 0; i < slots_.size(); ++i) {
        if (slots_[i]->reconnect_wanted) {
          target = int(i);
          break;
        }
      }
    }
    auto& slot = *slots_[std::size_t(target)];
    auto& cam = *cams_[std::size_t(target)];
    const std::int64_t t0 = monotonic_ns();
    {
      std::lock_guard lock(slot.mutex);
      cam.close(true);  // may block for the GVCP timeouts of a camera that is gone
    }
    auto backoff = config_.reconnect.initial_backoff;
    for (int attempt = 1;; ++attempt) {
      {
        std::lock_guard l2(mutex_);
        if (!running_) return;
      }
      try {
        std::lock_guard lock(slot.mutex);
        cam.open(config_.trigger);
        cam.start();
        cam.note_reconnect();
        slot.reconnect_wanted = false;
        slot.available_since_ns = realtime_ns();
        slot.available = true;
        spdlog::info("rig: camera {} reconnected after {} attempt(s), {:.1f} s", cam.label(),
                     attempt, double(monotonic_ns() - t0) * 1e-9);
        break;
      } catch (const std::exception& e) {
        spdlog::warn("rig: reconnect of camera {} failed (attempt {}): {}; retry in {} ms",
                     cam.label(), attempt, e.what(), backoff.count());
      }
      std::unique_lock lock(reconnect_mutex_);
      reconnect_cv_.wait_for(lock, backoff, [&] {
        std::lock_guard l2(mutex_);
        return !running_;
      });
      backoff = std::min(backoff * 2, config_.reconnect.max_backoff);
    }
  }
}

RigStats CameraRig::stats() const {
  RigStats s;
  {
    std::lock_guard lock(mutex_);
    s = counters_;
  }
  for (std::size_t i = 0; i < cams_.size(); ++i) {
    std::lock_guard lock(slots_[i]->mutex);
    s.cameras[i] = cams_[i]->stats();
    s.available[i] = slots_[i]->available;
  }
  return s;
}

}  // namespace spancal::acquire
