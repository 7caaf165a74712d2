#pragma once
// The systemd notification protocol (sd_notify(3)) for Type=notify: READY=1 once the service
// is configured and listening, STATUS= lines an operator sees in `systemctl status`,
// WATCHDOG=1 pings at half the interval systemd asks for (WATCHDOG_USEC), STOPPING=1.
// Without NOTIFY_SOCKET every call is a no-op, so the service runs the same outside systemd.
#include <chrono>
#include <optional>
#include <string>

namespace spancal::daemon {

class SystemdNotifier {
 public:
  SystemdNotifier();  // reads NOTIFY_SOCKET / WATCHDOG_USEC / WATCHDOG_PID once
  bool enabled() const { return enabled_; }
  // The ping period: half of WATCHDOG_USEC, when systemd asked for a watchdog.
  std::optional<std::chrono::microseconds> watchdogPeriod() const { return period_; }

  void ready(const std::string& status);
  void status(const std::string& status);
  void stopping();
  void watchdog();
  // Pings when the period has passed since the last ping; returns the time to the next one.
  std::chrono::microseconds watchdogIfDue();

 private:
  void send(const std::string& msg);
  bool enabled_ = false;
  std::optional<std::chrono::microseconds> period_;
  std::chrono::steady_clock::time_point last_ping_{};
};

// spdlog's default logger: the journal (with priorities) when started by systemd
// (JOURNAL_STREAM or INVOCATION_ID set), stderr otherwise. Returns "journald" or "stderr".
std::string setupLogging(const std::string& level = "info");

}  // namespace spancal::daemon
