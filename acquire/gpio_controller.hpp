#pragma once
// The GPIO poll loop: debounced input events (foot switch, seated contacts, confirm button)
// delivered through a pollable fd, and outputs (trigger pulse, lamps, buzzer). One thread
// polls the backend's fd and a wake-up eventfd, feeding Debouncers with the event
// timestamps; its timeout is the earliest debounce or buzzer deadline.
#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "acquire/debounce.hpp"
#include "acquire/gpio_backend.hpp"

namespace spancal::acquire {

struct InputEvent {
  std::string role;
  int input = -1;
  bool active = false;          // debounced logical level
  std::int64_t time_ns = 0;     // first edge of the burst (CLOCK_MONOTONIC)
  std::int64_t settled_ns = 0;  // last edge of the burst
};

enum class Lamp { Ready, Busy, Good, Bad };

class GpioController {
 public:
  GpioController(GpioConfig config, std::unique_ptr<GpioBackend> backend);
  ~GpioController();
  GpioController(const GpioController&) = delete;
  GpioController& operator=(const GpioController&) = delete;

  // Readable while events are queued (poll/epoll it in the daemon's main loop).
  int event_fd() const { return event_fd_; }
  std::optional<InputEvent> next_event();
  bool input_active(const std::string& role) const;  // debounced

  bool has_output(const std::string& role) const { return output_index(role) >= 0; }
  void set_output(const std::string& role, bool level);
  // High for `width`, then low, on the calling thread; returns the rising-edge time
  // (CLOCK_MONOTONIC). Throws ConfigError when the output is not configured.
  std::int64_t pulse(const std::string& role, std::chrono::microseconds width);
  std::int64_t trigger_pulse() { return pulse("trigger", config_.trigger_pulse_width); }
  // Exactly one of the status lamps on (those configured).
  void show(Lamp lamp);
  // Buzzer on now, off after `duration` (by the poll thread).
  void beep(std::chrono::milliseconds duration);

  GpioBackend& backend() { return *backend_; }

 private:
  void loop();
  int output_index(const std::string& role) const;
  int input_index(const std::string& role) const;
  void wake();

  GpioConfig config_;
  std::unique_ptr<GpioBackend> backend_;
  std::vector<Debouncer> debouncers_;  // poll thread
  int event_fd_ = -1;
  int wake_fd_ = -1;
  mutable std::mutex mutex_;
  std::deque<InputEvent> events_;
  std::vector<bool> stable_;
  std::mutex output_mutex_;
  std::int64_t buzzer_off_ns_ = 0;  // 0 = none pending
  bool stop_ = false;
  bool backend_hung_up_ = false;  // poll thread
  std::thread thread_;
};

}  // namespace spancal::acquire
