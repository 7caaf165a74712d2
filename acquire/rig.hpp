#pragma once
// A rig: every camera of a calibration set, triggered together, delivering frame sets.
//
// Threads: the caller triggers (trigger()) and takes sets (next_set()); a worker thread moves
// frames from the cameras' queues into the FrameSetAssembler and closes sets; a reconnect
// thread reopens lost cameras with exponential backoff. A camera is lost when Aravis reports
// control-lost (heartbeat) or when it delivered no frame for `missed_sets_before_lost`
// consecutive triggers; while lost its slots in new sets are filled with the reason at once,
// so sets keep flowing (incomplete) and the loss is visible in every report.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "acquire/action_command.hpp"
#include "acquire/bounded_queue.hpp"
#include "acquire/camera.hpp"
#include "acquire/frame_set.hpp"

namespace spancal::acquire {

struct ReconnectPolicy {
  std::chrono::milliseconds initial_backoff{200};
  std::chrono::milliseconds max_backoff{5000};
  int missed_sets_before_lost = 3;
};

struct RigConfig {
  std::vector<CameraConfig> cameras;
  TriggerConfig trigger;
  FrameSetConfig sets;
  int set_queue_depth = 4;  // bounded: oldest set dropped (and counted) when the consumer lags
  ReconnectPolicy reconnect;
  // Action mode: where ACTION_CMD datagrams go (subnet broadcast or each camera's address).
  std::vector<std::string> action_destinations{"255.255.255.255"};
  std::uint16_t action_port = kGvcpPort;
  // Hardware mode: drives the shared trigger wire (e.g. GpioController::pulse). Required.
  std::function<void()> hardware_pulse;
};

struct TriggerReport {
  std::uint64_t sequence = 0;
  std::int64_t time_ns = 0;  // host wall clock just before the first camera was triggered
  std::int64_t skew_ns = 0;  // software: last minus first trigger-call return time
  std::vector<int> skipped;  // cameras not triggered (lost / reconnecting / trigger failed)
};

struct RigStats {
  std::vector<StreamStats> cameras;
  std::vector<bool> available;
  std::uint64_t triggers = 0;
  std::uint64_t sets_complete = 0, sets_incomplete = 0, sets_dropped = 0;
  std::uint64_t unmatched_frames = 0;
  std::int64_t max_skew_ns = 0;
  double mean_skew_ns = 0;
};

class CameraRig {
 public:
  // openers[i] (if given and non-empty) opens camera i instead of its selector.
  explicit CameraRig(RigConfig config, std::vector<CameraOpener> openers = {});
  ~CameraRig();
  CameraRig(const CameraRig&) = delete;
  CameraRig& operator=(const CameraRig&) = delete;

  // Opens, configures and starts every camera (throws naming the first that fails), then the
  // worker and reconnect threads.
  void start();
  void stop();

  // One trigger to every available camera. Throws ConfigError in free-running mode.
  TriggerReport trigger();
  // Next closed set (complete or not), in trigger order.
  std::optional<FrameSet> next_set(std::chrono::nanoseconds timeout);

  RigStats stats() const;
  int size() const { return int(cams_.size()); }
  bool camera_available(int i) const { return slots_[std::size_t(i)]->available.load(); }
  Camera& camera(int i) { return *cams_[std::size_t(i)]; }
  const RigConfig& config() const { return config_; }

 private:
  struct Slot {
    std::mutex mutex;  // guards the Camera object against the reconnect thread
    std::atomic<bool> available{false};
    std::atomic<bool> reconnect_wanted{false};
    std::atomic<bool> trigger_failed{false};          // set by trigger(), acted on by the worker
    std::atomic<std::int64_t> available_since_ns{0};  // sets triggered earlier do not count
    int consecutive_misses = 0;                       // worker only
    std::string lost_reason;                          // worker writes before reconnect_wanted
  };
  void wake();
  void worker_loop();
  void reconnect_loop();
  void declare_lost(int i, const std::string& reason);

  RigConfig config_;
  std::vector<std::unique_ptr<Camera>> cams_;
  std::vector<std::unique_ptr<Slot>> slots_;
  std::unique_ptr<ActionCommandSender> action_;
  FrameSetAssembler assembler_;  // worker only
  BoundedQueue<FrameSet> out_;

  mutable std::mutex mutex_;  // guards the fields below
  std::condition_variable cv_;
  bool woken_ = false;
  bool running_ = false;
  std::vector<TriggerReport> trigger_inbox_;
  std::uint64_t next_sequence_ = 0;
  RigStats counters_;
  double skew_sum_ = 0;

  std::mutex reconnect_mutex_;
  std::condition_variable reconnect_cv_;
  std::thread worker_, reconnector_;
};

}  // namespace spancal::acquire
