// The installer's tools on the industrial PC: `spancal cameras` (what Aravis finds on the
// camera network and why a camera cannot be used), `spancal gpio list|watch|pulse` (the
// wiring of the operator panel, with the service's debounce) and `spancal config init` (a
// starting spancald.toml from the cameras found). docs/install.md shows them in use.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "acquire/discovery.hpp"
#include "acquire/gpio_controller.hpp"
#include "acquire/gpio_libgpiod.hpp"
#include "acquire/gpio_pipe_backend.hpp"
#include "calib/core/error.hpp"
#include "daemon/cli/commands.hpp"
#include "daemon/common/config.hpp"

namespace spancal::cli {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::atomic<bool> g_interrupted{false};
void onInterrupt(int) { g_interrupted = true; }

json cameraJson(const acquire::DiscoveredCamera& d) {
  return {{"device_id", d.device_id},
          {"vendor", d.vendor},
          {"model", d.model},
          {"serial", d.serial},
          {"protocol", d.protocol},
          {"address", d.address},
          {"mac", d.mac},
          {"interface", d.interface},
          {"interface_address", d.interface_address},
          {"interface_mtu", d.interface_mtu},
          {"link_speed_mbps", d.link_speed_mbps},
          {"packet_size", d.packet_size},
          {"sensor", {d.sensor_width, d.sensor_height}},
          {"user_id", d.user_id},
          {"known_defaults", d.known.family},
          {"reachable", d.reachable},
          {"why", d.why}};
}

int runCameras(bool as_json) {
  const auto found = acquire::discover_cameras(true);
  if (as_json) {
    json a = json::array();
    for (const auto& d : found) a.push_back(cameraJson(d));
    std::printf("%s\n", a.dump(2).c_str());
    return found.empty() ? 1 : 0;
  }
  if (found.empty()) {
    std::printf(
        "no cameras found. Check power and cabling, that the camera link's interface is up with "
        "an address (ip -br addr), and that no firewall drops UDP port 3956 (GVCP).\n");
    return 1;
  }
  int unusable = 0;
  for (const auto& d : found) {
    std::printf("%s\n", d.device_id.c_str());
    std::printf("  %s %s, serial %s%s\n", d.vendor.c_str(), d.model.c_str(), d.serial.c_str(),
                d.user_id.empty() ? "" : (", user id \"" + d.user_id + "\"").c_str());
    if (!d.address.empty()) {
      std::printf("  %s %s, MAC %s\n", d.protocol.c_str(), d.address.c_str(), d.mac.c_str());
      if (!d.interface.empty())
        std::printf("  via %s (%s), MTU %d, link %s\n", d.interface.c_str(),
                    d.interface_address.c_str(), d.interface_mtu,
                    d.link_speed_mbps > 0 ? (std::to_string(d.link_speed_mbps) + " Mb/s").c_str()
                                          : "speed unknown");
    } else {
      std::printf("  %s\n", d.protocol.c_str());
    }
    if (d.reachable) {
      std::printf("  reachable: sensor %dx%d, packet size %d B", d.sensor_width, d.sensor_height,
                  d.packet_size);
      if (d.packet_size > 0 && d.interface_mtu > 0 && d.packet_size > d.interface_mtu)
        std::printf(
            " (above the interface MTU %d: frames will not arrive; lower packet_size or "
            "enable jumbo frames)",
            d.interface_mtu);
      std::printf("\n");
      if (!d.known.family.empty())
        std::printf("  known camera: %s (trigger %s, auto exposure off, packet size negotiated)\n",
                    d.known.family.c_str(), d.known.trigger_line.c_str());
    } else {
      ++unusable;
      std::printf("  NOT reachable: %s\n", d.why.c_str());
    }
  }
  std::printf("%zu camera(s), %d not reachable\n", found.size(), unusable);
  return unusable ? 1 : 0;
}

// A commented configuration from the cameras found: every reachable camera with its serial,
// known-camera defaults written out, packet sizes from the interface MTU, staggered packet
// delays for cameras sharing a link, and a method R skeleton the installer completes.
std::string initialConfig(const std::vector<acquire::DiscoveredCamera>& found) {
  std::ostringstream t;
  t << "# spancald configuration written by `spancal config init` from the cameras found on\n"
       "# the network. Complete it: the intrinsics files (OpenCV YAML, their image size = each\n"
       "# camera's roi), the rod's pin groups and the GPIO lines, then check it with\n"
       "#   spancald --config /etc/spancald/spancald.toml --check\n"
       "# Every key is explained in /usr/share/doc/spancal/examples/spancald.toml.\n\n";
  std::map<std::string, int> on_link;
  std::vector<std::string> names;
  bool any_known_line = false;
  std::string trigger_line;
  for (const auto& d : found) {
    if (!d.reachable) {
      t << "# not reachable, left out: " << d.device_id << " (" << d.why << ")\n\n";
      continue;
    }
    const std::string name = "cam" + std::to_string(names.size() + 1);
    names.push_back(name);
    t << "[[camera]]\n# " << d.vendor << " " << d.model;
    if (!d.address.empty()) t << " at " << d.address;
    if (!d.interface.empty()) t << " via " << d.interface << " (MTU " << d.interface_mtu << ")";
    t << "\nname = \"" << name << "\"\nserial = \"" << d.serial << "\"\n";
    if (names.size() == 1) t << "role = \"base\"\n";
    t << "intrinsics = \"" << name << ".yaml\"   # calibrated at the roi below\n";
    t << "roi = [0, 0, " << d.sensor_width << ", " << d.sensor_height
      << "]   # x, y, width, height\n";
    t << "pixel_format = \"Mono8\"\nexposure_us = 4000.0\n";
    if (d.protocol == "GigEVision") {
      const int idx = on_link[d.interface]++;
      if (!d.known.family.empty()) {
        t << "# " << d.known.family
          << ": packet size negotiated at start when not set; auto exposure and gain are "
             "switched off\n";
        any_known_line = true;
        trigger_line = d.known.trigger_line;
      }
      if (d.interface_mtu >= 576) {
        // GevSCPSPacketSize counts the IP and UDP headers: the MTU, down to a multiple of 4.
        t << "packet_size = " << (std::min(d.interface_mtu, 9000) / 4) * 4
          << "   # the interface MTU (at most 9000, jumbo frames)\n";
      }
      const std::int64_t step =
          d.known.packet_delay_step_ns ? d.known.packet_delay_step_ns : 66'000;
      t << "packet_delay_ns = " << idx * step
        << (idx ? "   # staggered: another camera shares this link\n" : "\n");
      if (d.interface == "lo") t << "packet_socket = false   # loopback\n";
    }
    t << "\n";
  }
  if (names.empty())
    throw InputError("config init: no reachable camera found; see `spancal cameras`");
  t << "[trigger]\n# software | hardware (a GPIO \"trigger\" output wired to the cameras' input) | "
       "action | free-running\nmode = \"software\"\n";
  if (any_known_line)
    t << "# line = \"" << trigger_line << "\"   # hardware: default for these cameras\n";
  t << "\n[gpio]\nbackend = \"libgpiod\"\nchip = \"gpiochip0\"\ndebounce_ms = 10\n"
       "# Find the lines with `spancal gpio list`, test them with `spancal gpio watch`.\n"
       "[[gpio.input]]\nrole = \"foot_switch\"\nline = 17          # your wiring\n"
       "active_low = true\nbias = \"pull-up\"\n\n"
       "# The panel's buttons: a session starts without a terminal.\n"
       "[[gpio.input]]\nrole = \"start\"       # a calibration session\nline = 20\n"
       "active_low = true\nbias = \"pull-up\"\n\n"
       "[[gpio.input]]\nrole = \"check\"       # a rig check (docs/check.md)\nline = 21\n"
       "active_low = true\nbias = \"pull-up\"\n\n"
       "[[gpio.output]]\nrole = \"lamp_ready\"\nline = 22\n\n"
       "[[gpio.output]]\nrole = \"lamp_busy\"\nline = 23\n\n"
       "[[gpio.output]]\nrole = \"lamp_good\"\nline = 24\n\n"
       "[[gpio.output]]\nrole = \"lamp_bad\"\nline = 25\n\n";
  t << "[method]\ntype = \"R\"\n[method.rod]\ndirection_target = [1.0, 0.0, 0.0]\n"
       "# Each pin group: its offset along the rod and the cameras that see the target there.\n"
       "[[method.rod.group]]\nname = \"A\"\noffset_mm = 0.0\ncameras = [\""
    << names[0] << "\"]\n";
  if (names.size() > 1) {
    t << "\n[[method.rod.group]]\nname = \"B\"\noffset_mm = 2340.0   # measure yours\ncameras = [";
    for (std::size_t k = 1; k < names.size(); ++k)
      t << (k > 1 ? ", " : "") << "\"" << names[k] << "\"";
    t << "]\n";
  }
  t << "\n[plan]\nplacements = 6\n";
  // Stated, not left out: without them the solve takes every input as exact and its 1σ is the
  // detection noise alone (10-16x too small with real intrinsics, docs/accuracy.md).
  t << "\n# How well the inputs are known (docs/daemon.md \"Tolerances\"); typical values of a\n"
       "# good rig: replace them with your own. A camera whose intrinsics file carries a\n"
       "# covariance (as `spancal intrinsics` writes it) uses that instead of intrinsics_sigma.\n"
       "[tolerances]\n"
       "intrinsics_sigma = { fx = 0.3, fy = 0.3, cx = 0.3, cy = 0.3, k1 = 0.001, p1 = 0.0002, "
       "p2 = 0.0002 }\n"
       "rod_offset_sigma_mm = 0.02       # pin holes, 1σ\n"
       "plate_scale_sigma = 1e-4         # the plate's pitch and circles, relative 1σ\n"
       "temperature_difference_k = 0     # rod and plate minus 20 °C (their drawings' reference)\n"
       "temperature_sigma_k = 2          # 1σ of that difference\n";
  return t.str();
}

acquire::GpioConfig gpioOf(const std::string& config_file, std::string* backend) {
  const daemon::DaemonConfig c = daemon::loadConfig(config_file);
  if (backend) *backend = c.gpio_backend;
  return c.gpio;
}

std::unique_ptr<acquire::GpioController> openGpio(const std::string& config_file,
                                                  const std::string& fifo) {
  std::string backend;
  const acquire::GpioConfig g = gpioOf(config_file, &backend);
  if (!fifo.empty()) {
    const int fd = ::open(fifo.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) throw InputError(fifo + ": cannot open the GPIO FIFO");
    return std::make_unique<acquire::GpioController>(
        g, std::make_unique<acquire::PipeGpioBackend>(g, fd));
  }
  if (backend == "none")
    throw InputError(config_file + ": [gpio] backend is \"none\": no GPIO to test");
  return std::make_unique<acquire::GpioController>(g,
                                                   std::make_unique<acquire::LibgpiodBackend>(g));
}

}  // namespace

std::vector<std::pair<CLI::App*, Runner>> addRigCommands(CLI::App& app) {
  std::vector<std::pair<CLI::App*, Runner>> out;

  auto* cams = app.add_subcommand(
      "cameras",
      "Find the cameras (Aravis discovery): identity, address, interface, MTU, link, "
      "whether each can be opened and why not");
  auto cams_json = std::make_shared<bool>(false);
  cams->add_flag("--json", *cams_json, "print JSON (one object per camera)");
  out.emplace_back(cams, [cams_json] { return runCameras(*cams_json); });

  auto* gpio = app.add_subcommand("gpio", "Test the operator panel's wiring");
  gpio->require_subcommand(1);
  auto config = std::make_shared<std::string>("/etc/spancald/spancald.toml");
  auto fifo = std::make_shared<std::string>();
  auto dev = std::make_shared<std::string>("/dev");
  auto* list = gpio->add_subcommand("list", "List the GPIO chips' lines, names and users");
  list->add_option("--dev", *dev, "folder of the gpiochip devices")->capture_default_str();
  out.emplace_back(list, [dev] {
    const auto chips = acquire::list_gpio_chips(*dev);
    if (chips.empty()) {
      std::printf(
          "no GPIO chips in %s (no gpiolib driver for this board's GPIO, or the "
          "device nodes are not there)\n",
          dev->c_str());
      return 1;
    }
    for (const auto& c : chips) {
      std::printf("%s [%s] %zu lines (%s)\n", c.name.c_str(), c.label.c_str(), c.lines.size(),
                  c.path.c_str());
      for (const auto& l : c.lines)
        std::printf("  line %3u: %-16s %-6s %s%s\n", l.offset,
                    l.name.empty() ? "unnamed" : ("\"" + l.name + "\"").c_str(),
                    l.output ? "output" : "input",
                    l.used ? ("used by " + l.consumer).c_str() : "unused",
                    l.active_low ? " active-low" : "");
    }
    return 0;
  });

  auto seconds = std::make_shared<double>(0);
  auto* watch = gpio->add_subcommand(
      "watch", "Print the configured inputs' debounced changes live (Ctrl-C ends)");
  watch->add_option("--config,-c", *config, "spancald configuration (its [gpio])")
      ->capture_default_str();
  watch->add_option("--seconds", *seconds, "stop after this long (0: until Ctrl-C)")
      ->capture_default_str();
  watch->add_option("--gpio-fifo", *fifo, "pipe backend: read edges from this FIFO (tests)");
  out.emplace_back(watch, [config, fifo, seconds] {
    auto ctl = openGpio(*config, *fifo);
    const acquire::GpioConfig g = gpioOf(*config, nullptr);
    std::printf("watching %zu input(s)", g.inputs.size());
    for (const auto& in : g.inputs)
      std::printf(" %s (line %s, debounce %lld ms)", in.role.c_str(), in.line.c_str(),
                  static_cast<long long>(in.debounce.count() / 1000));
    std::printf("\n");
    std::fflush(stdout);
    struct sigaction sa {};
    sa.sa_handler = onInterrupt;
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    const auto start = std::chrono::steady_clock::now();
    std::int64_t t0 = 0;
    while (!g_interrupted) {
      if (*seconds > 0 &&
          std::chrono::steady_clock::now() - start > std::chrono::duration<double>(*seconds))
        break;
      pollfd p{ctl->event_fd(), POLLIN, 0};
      ::poll(&p, 1, 100);
      while (auto e = ctl->next_event()) {
        if (t0 == 0) t0 = e->time_ns;
        std::printf("%10.3f s  %-14s %s  (bounce %.1f ms)\n", double(e->time_ns - t0) * 1e-9,
                    e->role.c_str(), e->active ? "ACTIVE  " : "released",
                    double(e->settled_ns - e->time_ns) * 1e-6);
        std::fflush(stdout);
      }
    }
    return 0;
  });

  auto role = std::make_shared<std::string>();
  auto ms = std::make_shared<int>(500);
  auto* pulse = gpio->add_subcommand("pulse", "Drive a configured output on for a while");
  pulse->add_option("role", *role, "lamp_ready, lamp_busy, lamp_good, lamp_bad, buzzer, trigger")
      ->required();
  pulse->add_option("--config,-c", *config, "spancald configuration (its [gpio])")
      ->capture_default_str();
  pulse->add_option("--ms", *ms, "how long the output stays on")
      ->capture_default_str()
      ->check(CLI::Range(1, 60000));
  pulse->add_option("--gpio-fifo", *fifo, "pipe backend (tests)");
  out.emplace_back(pulse, [config, fifo, role, ms] {
    auto ctl = openGpio(*config, *fifo);
    if (!ctl->has_output(*role))
      throw InputError("no [[gpio.output]] with role '" + *role + "' in " + *config);
    ctl->pulse(*role, std::chrono::milliseconds(*ms));
    std::printf("%s: on for %d ms, now off\n", role->c_str(), *ms);
    return 0;
  });

  auto* cfg = app.add_subcommand("config", "Configuration files");
  cfg->require_subcommand(1);
  auto* init = cfg->add_subcommand(
      "init", "Write a commented spancald.toml from the cameras found on the network");
  auto path = std::make_shared<std::string>("-");
  auto force = std::make_shared<bool>(false);
  init->add_option("--output,-o", *path, "file to write ('-': standard output)")
      ->capture_default_str();
  init->add_flag("--force", *force, "overwrite an existing file");
  out.emplace_back(init, [path, force] {
    const std::string text = initialConfig(acquire::discover_cameras(true));
    if (*path == "-") {
      std::fputs(text.c_str(), stdout);
      return 0;
    }
    if (fs::exists(*path) && !*force)
      throw InputError(*path + ": exists; give --force to overwrite it");
    std::ofstream(*path) << text;
    std::fprintf(
        stderr,
        "wrote %s; add the intrinsics files and check it with spancald --config %s --check\n",
        path->c_str(), path->c_str());
    return 0;
  });
  return out;
}

}  // namespace spancal::cli
