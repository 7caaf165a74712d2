#include "daemon/spancald/notify.hpp"

#include <systemd/sd-daemon.h>

#include <cstdlib>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/systemd_sink.h>
#include <spdlog/spdlog.h>

namespace spancal::daemon {

SystemdNotifier::SystemdNotifier() {
  enabled_ = std::getenv("NOTIFY_SOCKET") != nullptr;
  std::uint64_t usec = 0;
  // 0 = not asked, > 0 = asked for this process.
  if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0)
    period_ = std::chrono::microseconds(static_cast<std::int64_t>(usec / 2));
  last_ping_ = std::chrono::steady_clock::now();
}

void SystemdNotifier::send(const std::string& msg) {
  if (!enabled_) return;
  const int r = sd_notify(0, msg.c_str());
  if (r < 0) spdlog::warn("sd_notify({}) failed: error {}", msg.substr(0, msg.find('=')), -r);
}

void SystemdNotifier::ready(const std::string& s) { send("READY=1\nSTATUS=" + s); }
void SystemdNotifier::status(const std::string& s) { send("STATUS=" + s); }
void SystemdNotifier::stopping() { send("STOPPING=1"); }

void SystemdNotifier::watchdog() {
  last_ping_ = std::chrono::steady_clock::now();
  send("WATCHDOG=1");
}

std::chrono::microseconds SystemdNotifier::watchdogIfDue() {
  if (!period_) return std::chrono::microseconds(std::chrono::hours(1));
  const auto now = std::chrono::steady_clock::now();
  const auto since = std::chrono::duration_cast<std::chrono::microseconds>(now - last_ping_);
  if (since >= *period_) {
    watchdog();
    return *period_;
  }
  return *period_ - since;
}

std::string setupLogging(const std::string& level) {
  const bool journal = std::getenv("JOURNAL_STREAM") || std::getenv("INVOCATION_ID");
  std::shared_ptr<spdlog::logger> logger;
  if (journal) {
    auto sink = std::make_shared<spdlog::sinks::systemd_sink_mt>("spancald");
    logger = std::make_shared<spdlog::logger>("spancald", sink);
    logger->set_pattern("%v");  // the journal adds time, unit and priority
  } else {
    logger = std::make_shared<spdlog::logger>(
        "spancald", std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  }
  logger->set_level(spdlog::level::from_str(level));
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
  return journal ? "journald" : "stderr";
}

}  // namespace spancal::daemon
