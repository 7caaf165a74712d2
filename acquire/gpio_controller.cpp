#include "acquire/gpio_controller.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <limits>

#include <spdlog/spdlog.h>

#include "acquire/clock.hpp"
#include "acquire/errors.hpp"

namespace spancal::acquire {

Bias bias_from_string(const std::string& s) {
  if (s == "as-is" || s.empty()) return Bias::AsIs;
  if (s == "disable") return Bias::Disable;
  if (s == "pull-up") return Bias::PullUp;
  if (s == "pull-down") return Bias::PullDown;
  throw ConfigError("GPIO bias '" + s + "': use as-is, disable, pull-up or pull-down");
}

GpioController::GpioController(GpioConfig config, std::unique_ptr<GpioBackend> backend)
    : config_(std::move(config)), backend_(std::move(backend)) {
  for (std::size_t i = 0; i < config_.inputs.size(); ++i) {
    const bool level = backend_->read_input(int(i));
    debouncers_.emplace_back(level, std::int64_t(config_.inputs[i].debounce.count()) * 1000);
    stable_.push_back(level);
  }
  event_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  wake_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (event_fd_ < 0 || wake_fd_ < 0) throw DeviceError("GPIO: eventfd failed");
  thread_ = std::thread([this] { loop(); });
}

GpioController::~GpioController() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake();
  thread_.join();
  close(event_fd_);
  close(wake_fd_);
}

void GpioController::wake() {
  const std::uint64_t one = 1;
  [[maybe_unused]] auto n = write(wake_fd_, &one, sizeof one);
}

void GpioController::loop() {
  std::vector<RawEdge> edges;
  for (;;) {
    std::int64_t deadline = std::numeric_limits<std::int64_t>::max();
    for (const auto& d : debouncers_) deadline = std::min(deadline, d.deadline());
    {
      std::lock_guard lock(mutex_);
      if (stop_) return;
      if (buzzer_off_ns_ != 0) deadline = std::min(deadline, buzzer_off_ns_);
    }
    int timeout_ms = -1;
    if (deadline != std::numeric_limits<std::int64_t>::max()) {
      const std::int64_t left = deadline - monotonic_ns();
      timeout_ms = left <= 0 ? 0 : int((left + 999'999) / 1'000'000);
    }
    pollfd fds[2] = {{backend_hung_up_ ? -1 : backend_->fd(), POLLIN, 0}, {wake_fd_, POLLIN, 0}};
    poll(fds, 2, timeout_ms);
    if (fds[1].revents & POLLIN) {
      std::uint64_t v;
      [[maybe_unused]] auto n = read(wake_fd_, &v, sizeof v);
    }
    edges.clear();
    if (fds[0].revents & POLLIN) backend_->read_edges(edges);
    if ((fds[0].revents & (POLLHUP | POLLERR)) && !(fds[0].revents & POLLIN)) {
      // A FIFO whose writer went away: stop polling it rather than spin.
      backend_hung_up_ = true;
      spdlog::error("GPIO: input source hung up; no more input events");
    }
    for (const auto& e : edges) {
      if (e.input >= 0 && std::size_t(e.input) < debouncers_.size()) {
        debouncers_[std::size_t(e.input)].on_edge(e.level, e.time_ns);
      }
    }
    const std::int64_t now = monotonic_ns();
    std::lock_guard lock(mutex_);
    for (std::size_t i = 0; i < debouncers_.size(); ++i) {
      if (auto d = debouncers_[i].poll(now)) {
        stable_[i] = d->level;
        events_.push_back({config_.inputs[i].role, int(i), d->level, d->time_ns, d->settled_ns});
        const std::uint64_t one = 1;
        [[maybe_unused]] auto n = write(event_fd_, &one, sizeof one);
      }
    }
    if (buzzer_off_ns_ != 0 && now >= buzzer_off_ns_) {
      buzzer_off_ns_ = 0;
      set_output("buzzer", false);
    }
  }
}

std::optional<InputEvent> GpioController::next_event() {
  std::lock_guard lock(mutex_);
  if (events_.empty()) return std::nullopt;
  InputEvent e = std::move(events_.front());
  events_.pop_front();
  if (events_.empty()) {
    std::uint64_t v;
    [[maybe_unused]] auto n = read(event_fd_, &v, sizeof v);
  }
  return e;
}

bool GpioController::input_active(const std::string& role) const {
  const int i = input_index(role);
  if (i < 0) throw ConfigError("GPIO: no input '" + role + "' configured");
  std::lock_guard lock(mutex_);
  return stable_[std::size_t(i)];
}

int GpioController::output_index(const std::string& role) const {
  for (std::size_t i = 0; i < config_.outputs.size(); ++i) {
    if (config_.outputs[i].role == role) return int(i);
  }
  return -1;
}

int GpioController::input_index(const std::string& role) const {
  for (std::size_t i = 0; i < config_.inputs.size(); ++i) {
    if (config_.inputs[i].role == role) return int(i);
  }
  return -1;
}

void GpioController::set_output(const std::string& role, bool level) {
  const int i = output_index(role);
  if (i < 0) throw ConfigError("GPIO: no output '" + role + "' configured");
  std::lock_guard lock(output_mutex_);
  backend_->write_output(i, level);
}

std::int64_t GpioController::pulse(const std::string& role, std::chrono::microseconds width) {
  const int i = output_index(role);
  if (i < 0) throw ConfigError("GPIO: no output '" + role + "' configured for a pulse");
  std::lock_guard lock(output_mutex_);
  backend_->write_output(i, true);
  const std::int64_t t0 = monotonic_ns();
  // Absolute sleep: the width does not grow by the time write_output took.
  const std::int64_t end = t0 + std::int64_t(width.count()) * 1000;
  timespec ts{time_t(end / 1'000'000'000), long(end % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
  }
  backend_->write_output(i, false);
  return t0;
}

void GpioController::show(Lamp lamp) {
  static const char* roles[] = {"lamp_ready", "lamp_busy", "lamp_good", "lamp_bad"};
  for (int k = 0; k < 4; ++k) {
    if (has_output(roles[k])) set_output(roles[k], k == int(lamp));
  }
}

void GpioController::beep(std::chrono::milliseconds duration) {
  set_output("buzzer", true);
  {
    std::lock_guard lock(mutex_);
    buzzer_off_ns_ = monotonic_ns() + std::int64_t(duration.count()) * 1'000'000;
  }
  wake();
}

}  // namespace spancal::acquire
