// spancald — the headless calibration service. See docs/daemon.md.
//   spancald --config /etc/spancald/spancald.toml [--gpio-fifo PATH] [--log-level info]
//   spancald --config FILE --check      (validate the configuration and exit)
#include <fcntl.h>
#include <signal.h>

#include <atomic>
#include <iostream>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "acquire/gpio_libgpiod.hpp"
#include "acquire/gpio_pipe_backend.hpp"
#include "acquire/rig.hpp"
#include "calib/core/error.hpp"
#include "daemon/common/config.hpp"
#include "daemon/common/config_checks.hpp"
#include "daemon/common/start_probe.hpp"
#include "daemon/spancald/real_seams.hpp"
#include "daemon/spancald/service.hpp"
#include "spancal_version.hpp"

namespace {
std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"spancald: calibration service for cameras without a common field of view"};
  std::string config_file = "/etc/spancald/spancald.toml", fifo, level = "info";
  bool check = false;
  app.option_defaults()->always_capture_default();  // --help shows the defaults
  app.add_option("--config,-c", config_file, "configuration file (TOML)");
  app.add_option("--gpio-fifo", fifo, "pipe GPIO backend: read input edges from this FIFO");
  app.add_option("--log-level", level, "trace, debug, info, warn, error");
  app.add_flag("--check", check, "check the configuration and exit");
  app.set_version_flag("--version", std::string("spancald ") + spancal::kVersion);
  CLI11_PARSE(app, argc, argv);
  spancal::daemon::setupLogging(level);

  using namespace spancal;
  std::unique_ptr<daemon::DaemonConfig> config;
  // A check says what a start would refuse; it is not itself a start that stops.
  const char* refused = check ? "configuration refused" : "configuration refused, not starting";
  try {
    config = std::make_unique<daemon::DaemonConfig>(daemon::loadConfig(config_file));
  } catch (const std::exception& e) {
    spdlog::critical("{}: {}", refused, e.what());
    return 1;
  }
  // What the machine must provide: checked by --check, and again before starting.
  std::vector<std::string> problems = daemon::checkEnvironment(*config);
  for (const auto& p : problems) spdlog::critical("{}: {}", refused, p);
  const auto notes = daemon::describeInputUncertainty(*config);
  if (check) {
    // What the start opens, opened (and closed): every failure it would meet, all at once.
    const daemon::StartProbe probe = daemon::probeStart(*config, fifo);
    for (const auto& f : probe.failures) spdlog::critical("the start would fail: {}", f);
    if (!problems.empty() || !probe.failures.empty()) {
      std::cout << config_file << ": REFUSED (" << problems.size() + probe.failures.size()
                << " problem(s), listed above)\n";
      for (const auto& n : probe.notes) std::cout << "  note: " << n << "\n";
      return 1;
    }
    std::cout << config_file << ": OK (" << config->cameras.size() << " cameras, "
              << config->plan.size() << " placements)\n";
    for (const auto& n : probe.notes) std::cout << "  note: " << n << "\n";
    for (const auto& n : notes) std::cout << "  " << (n.exact ? "note: " : "") << n.text << "\n";
    return 0;
  }
  if (!problems.empty()) return 1;
  for (const auto& n : notes) {
    if (n.exact)
      spdlog::warn("{}", n.text);
    else
      spdlog::info("{}", n.text);
  }
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);

  try {
    // Before any camera or GPIO line is opened: a second instance on this output folder or
    // socket is refused here, naming the process that holds it, and the first keeps both.
    auto instance_lock = std::make_unique<daemon::InstanceLock>(config->output.dir, "output.dir");
    daemon::clearStaleSocket(config->control.socket.string());
    std::unique_ptr<acquire::GpioController> gpio;
    if (config->gpio_backend == "libgpiod") {
      gpio = std::make_unique<acquire::GpioController>(
          config->gpio, std::make_unique<acquire::LibgpiodBackend>(config->gpio));
    } else if (config->gpio_backend == "pipe") {
      const int fd = fifo.empty() ? -1 : ::open(fifo.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
      if (!fifo.empty() && fd < 0) throw InputError(fifo + ": cannot open the GPIO FIFO");
      auto backend = fd >= 0 ? std::make_unique<acquire::PipeGpioBackend>(config->gpio, fd)
                             : std::make_unique<acquire::PipeGpioBackend>(config->gpio);
      gpio = std::make_unique<acquire::GpioController>(config->gpio, std::move(backend));
    }
    acquire::RigConfig rc;
    std::vector<std::string> names;
    for (const auto& c : config->cameras) {
      rc.cameras.push_back(c.acquisition);
      names.push_back(c.name);
    }
    rc.trigger = config->trigger;
    rc.sets = config->sets;
    if (gpio && gpio->has_output("trigger"))
      rc.hardware_pulse = [g = gpio.get()] { g->trigger_pulse(); };
    // A camera missing at start does not stop the service: it is reported (status, log) and
    // sessions are refused naming it until the rig starts.
    daemon::ServiceParts parts;
    parts.frames =
        std::make_unique<daemon::RigFrameSource>(rc, names, config->behaviour.frame_timeout);
    parts.detector = daemon::makeDetector(*config);
    parts.solver = daemon::makeSolver(*config);
    parts.gpio = gpio.get();
    parts.instance_lock = std::move(instance_lock);
    daemon::Service service(*config, std::move(parts));
    service.run(g_stop);
    spdlog::info("stopping");
  } catch (const std::exception& e) {
    spdlog::critical("not starting: {}", e.what());
    return 1;
  }
  return 0;
}
