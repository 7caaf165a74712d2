// The installer's path through the real programs: `spancal cameras` and `spancal config init`
// against GigE Vision fakes on their own 127.0.0.x (a network namespace the test makes), the
// written file checked by `spancald --check`, and spancald refusing at start a camera whose
// image size is not its intrinsics' (the 2048x2048 fake sensor with 512x512 intrinsics).
// What needs no camera runs without a namespace, anywhere: --check refusing a tolerance or a roi
// at its line and key, and `spancal gpio watch/pulse/list` through the pipe backend.
#include <arv.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "calib/io/intrinsics_file.hpp"
#include "tests/acquire/netns.hpp"
#include "tests/daemon/control_client.hpp"
#include "tests/support/temp_dir.hpp"

namespace spancal {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct ShellRun {
  int code = -1;
  std::string out;
};
ShellRun sh(const std::string& cmd) {
  ShellRun r;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> b{};
  size_t n = 0;
  while ((n = std::fread(b.data(), 1, b.size(), p)) > 0) r.out.append(b.data(), n);
  const int st = ::pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

void writeIntrinsics(const fs::path& file, int w, int h) {
  CameraIntrinsics k;
  k.fx = k.fy = 1.2 * w;
  k.cx = w / 2.0;
  k.cy = h / 2.0;
  k.width = w;
  k.height = h;
  std::ofstream(file) << intrinsicsToYaml(k);
}

std::string camerasAndConfigInit(const fs::path& dir) {
  std::ostringstream fail;
  std::vector<ArvGvFakeCamera*> fakes;
  for (int i = 0; i < 2; ++i) {
    const std::string ip = "127.0.0." + std::to_string(2 + i);
    ArvGvFakeCamera* gv = arv_gv_fake_camera_new(ip.c_str(), ("TOOL" + std::to_string(i)).c_str());
    if (!gv || !arv_gv_fake_camera_is_running(gv)) return "GV fake on " + ip + " did not start";
    fakes.push_back(gv);
  }
  const std::string cli = SPANCAL_CLI, daemon = SPANCALD_BIN;

  // Discovery: both fakes, on lo, reachable, with their sensor and packet size.
  const ShellRun cams = sh(cli + " cameras");
  std::printf("%s", cams.out.c_str());
  if (cams.code != 0) fail << "spancal cameras exit " << cams.code << ":\n" << cams.out << "\n";
  for (const char* want : {"Aravis-Fake-TOOL0", "Aravis-Fake-TOOL1", "127.0.0.2", "127.0.0.3",
                           "via lo", "reachable: sensor 2048x2048", "2 camera(s), 0 not reachable"})
    if (cams.out.find(want) == std::string::npos) fail << "cameras: no '" << want << "'\n";
  const ShellRun js = sh(cli + " cameras --json");
  const json a = json::parse(js.out, nullptr, false);
  if (!a.is_array() || a.size() != 2) {
    fail << "cameras --json: " << js.out << "\n";
  } else {
    for (const auto& c : a)
      if (!c.value("reachable", false) || c.value("interface", "") != "lo" ||
          c.value("packet_size", 0) <= 0 || c.value("interface_mtu", 0) <= 0)
        fail << "cameras --json entry: " << c.dump() << "\n";
  }

  // config init -> intrinsics of the sensor's size -> spancald --check is clean.
  const fs::path cfg = dir / "spancald.toml";
  const ShellRun init = sh(cli + " config init -o " + cfg.string());
  if (init.code != 0) fail << "config init exit " << init.code << ": " << init.out << "\n";
  if (sh(cli + " config init -o " + cfg.string()).code != 1)
    fail << "config init overwrote an existing file without --force\n";
  writeIntrinsics(dir / "cam1.yaml", 2048, 2048);
  writeIntrinsics(dir / "cam2.yaml", 2048, 2048);
  std::string text;
  {
    std::ifstream in(cfg);
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  for (const char* want : {"serial = \"TOOL0\"", "serial = \"TOOL1\"", "roi = [0, 0, 2048, 2048]",
                           "packet_socket = false", "packet_delay_ns = 66000", "role = \"start\"",
                           "role = \"check\"", "role = \"lamp_good\""})
    if (text.find(want) == std::string::npos)
      fail << "config init: no '" << want << "' in\n" << text;
  // The generated socket lives in /run/spancald, which the package's tmpfiles.d makes and
  // --check requires; this machine has no such folder, so the test points it at its own.
  // (config init writes no [control] section: the default socket is /run/spancald/control.sock.)
  // Its folders (/var/lib/spancald) and GPIO chip are the target's: --check opens what a start
  // opens, so they are pointed at the test's folder and the pipe backend here.
  if (text.find("[control]") == std::string::npos)
    std::ofstream(cfg, std::ios::app)
        << "\n[control]\nsocket = \"" << (dir / "control.sock").string() << "\"\n";
  {
    std::ifstream in(cfg);
    std::stringstream ss;
    ss << in.rdbuf();
    std::string t =
        std::regex_replace(ss.str(), std::regex("backend = \"libgpiod\""), "backend = \"pipe\"");
    t += "[output]\ndir = \"" + (dir / "init-out").string() + "\"\n[sessions]\ndir = \"" +
         (dir / "init-sessions").string() + "\"\n";
    std::ofstream(cfg) << t;
  }
  const ShellRun check = sh(daemon + " --config " + cfg.string() + " --check");
  if (check.code != 0 || check.out.find(": OK (2 cameras") == std::string::npos ||
      check.out.find("not reachable") != std::string::npos)
    fail << "spancald --check on the generated file (both cameras reachable): " << check.out
         << "\n";
  // The generated file states every input's 1σ, and --check says where each comes from.
  for (const char* want : {"camera cam1: intrinsics refined, 1σ from [tolerances] intrinsics_sigma",
                           "rod offsets: 1σ 0.02", "plate scale: 1σ 0.0001",
                           "temperature: 0 K from the reference, 1σ 2 K"})
    if (check.out.find(want) == std::string::npos)
      fail << "spancald --check: no '" << want << "' in " << check.out << "\n";
  if (check.out.find("note:") != std::string::npos)
    fail << "spancald --check: an input taken as exact in the generated file: " << check.out;

  // Intrinsics of 512x512 and no roi: spancald starts, but refuses the camera, naming it.
  const fs::path small = dir / "small.toml";
  std::string s2 = std::regex_replace(text, std::regex("roi = \\[0, 0, 2048, 2048\\][^\n]*\n"), "");
  s2 = std::regex_replace(s2, std::regex("backend = \"libgpiod\""), "backend = \"none\"");
  s2 += "\n[control]\nsocket = \"" + (dir / "c.sock").string() + "\"\nallowed_groups = []\n" +
        "[output]\ndir = \"" + (dir / "out").string() + "\"\n[sessions]\ndir = \"" +
        (dir / "sessions").string() + "\"\n";
  std::ofstream(small) << s2;
  writeIntrinsics(dir / "cam2.yaml", 512, 512);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const std::string log = (dir / "small.log").string();
    std::freopen(log.c_str(), "w", stdout);
    std::freopen(log.c_str(), "a", stderr);
    ::execl(daemon.c_str(), daemon.c_str(), "--config", small.c_str(), nullptr);
    _exit(127);
  }
  json st;
  for (int i = 0; i < 200 && !st.is_object(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    testing::ControlClient c((dir / "c.sock").string());
    if (!c.connected()) continue;
    if (const auto l = c.request(R"({"cmd":"status"})")) st = json::parse(*l, nullptr, false);
  }
  const std::string why =
      st.is_object() ? st["status"]["unavailable_cameras"].value("cam2", "") : std::string();
  if (why.find("delivers 2048x2048 images") == std::string::npos ||
      why.find("are for 512x512") == std::string::npos)
    fail << "cam2 with 512x512 intrinsics on a 2048x2048 sensor: status " << st.dump() << "\n";
  if (st.is_object() && st["status"]["unavailable_cameras"].contains("cam1"))
    fail << "cam1 refused too: " << st.dump() << "\n";
  // Said as a refusal of its configuration, not as a camera missing, and not retried: a
  // retry (1 s after the start) could never succeed. The camera is never logged "accepted".
  if (why.rfind("refused: ", 0) != 0 || why.find("restart spancald") == std::string::npos)
    fail << "cam2's size mismatch is not said as a refusal of its configuration: " << why << "\n";
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  {
    std::ifstream in(dir / "small.log");
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string log = ss.str();
    if (log.find("trying to start the cameras again") != std::string::npos)
      fail << "the rig is retried after a configuration refusal:\n" << log << "\n";
    if (std::regex_search(log, std::regex("TOOL1[^\n]* accepted: ")))
      fail << "the refused camera was logged as accepted:\n" << log << "\n";
  }
  testing::ControlClient c((dir / "c.sock").string());
  const auto refused = c.request(R"({"cmd":"start"})");
  if (!refused || refused->find("cam2") == std::string::npos ||
      json::parse(*refused, nullptr, false).value("ok", true))
    fail << "start with cam2 refused should name it: " << refused.value_or("(none)") << "\n";
  ::kill(pid, SIGTERM);
  ::waitpid(pid, nullptr, 0);
  for (auto* f : fakes) g_object_unref(f);
  return fail.str();
}

// A configuration as `spancal config init` writes it for two GigE Vision cameras of 2048x2048 on
// lo, with intrinsics of that size and the socket in the test's folder: what the refusals and
// the GPIO tools below start from, so that they need no camera and no network namespace.
std::string twoCameraConfig(const fs::path& dir) {
  std::string t;
  for (int i = 0; i < 2; ++i) {
    const std::string name = "cam" + std::to_string(i + 1);
    writeIntrinsics(dir / (name + ".yaml"), 2048, 2048);
    t += "[[camera]]\nname = \"" + name + "\"\nserial = \"TOOL" + std::to_string(i) + "\"\n" +
         (i == 0 ? "role = \"base\"\n" : "") + "intrinsics = \"" + name +
         ".yaml\"\nroi = [0, 0, 2048, 2048]\npixel_format = \"Mono8\"\nexposure_us = 4000.0\n" +
         "packet_size = 9000\npacket_delay_ns = " + std::to_string(66000 * i) +
         "\npacket_socket = false\n\n";
  }
  t +=
      "[trigger]\nmode = \"software\"\n\n"
      "[gpio]\nbackend = \"pipe\"\nchip = \"gpiochip0\"\ndebounce_ms = 10\n"
      "[[gpio.input]]\nrole = \"foot_switch\"\nline = 17\nactive_low = true\nbias = \"pull-up\"\n\n"
      "[[gpio.output]]\nrole = \"lamp_ready\"\nline = 22\n\n"
      "[method]\ntype = \"R\"\n[method.rod]\ndirection_target = [1.0, 0.0, 0.0]\n"
      "[[method.rod.group]]\nname = \"A\"\noffset_mm = 0.0\ncameras = [\"cam1\"]\n"
      "[[method.rod.group]]\nname = \"B\"\noffset_mm = 2340.0\ncameras = [\"cam2\"]\n\n"
      "[plan]\nplacements = 6\n\n"
      "[tolerances]\n"
      "intrinsics_sigma = { fx = 0.3, fy = 0.3, cx = 0.3, cy = 0.3, k1 = 0.001, p1 = 0.0002, "
      "p2 = 0.0002 }\n"
      "rod_offset_sigma_mm = 0.02\nplate_scale_sigma = 1e-4\ntemperature_difference_k = 0\n"
      "temperature_sigma_k = 2\n\n";
  return t + "[control]\nsocket = \"" + (dir / "control.sock").string() + "\"\n" +
         "[output]\ndir = \"" + (dir / "out").string() + "\"\n[sessions]\ndir = \"" +
         (dir / "sessions").string() + "\"\n";
}

// `spancald --check` refusing one changed value at a time in `text` (which --check accepts),
// and `spancal gpio watch/pulse/list` on its GPIO section through the pipe backend.
std::string checkRefusalsAndGpioTools(const fs::path& dir, const std::string& text) {
  std::ostringstream fail;
  const std::string cli = SPANCAL_CLI, daemon = SPANCALD_BIN;
  auto replaced = [&](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    if (at == std::string::npos) {
      fail << "the configuration has no '" << from << "' to change\n";
      return text;
    }
    return std::string(text).replace(at, from.size(), to);
  };
  // A plate tolerance in percent: refused by --check at its line and key.
  const fs::path pct = dir / "bad-tolerance.toml";
  std::ofstream(pct) << replaced("plate_scale_sigma = 1e-4", "plate_scale_sigma = 0.01%");
  const ShellRun percent = sh(daemon + " --config " + pct.string() + " --check");
  if (percent.code != 1 || percent.out.find("bad-tolerance.toml:") == std::string::npos)
    fail << "plate_scale_sigma = 0.01%: exit " << percent.code << ": " << percent.out << "\n";
  const fs::path big = dir / "big-tolerance.toml";
  std::ofstream(big) << replaced("plate_scale_sigma = 1e-4", "plate_scale_sigma = 0.5");
  const ShellRun half = sh(daemon + " --config " + big.string() + " --check");
  if (half.code != 1 ||
      !std::regex_search(
          half.out,
          std::regex(
              R"(big-tolerance\.toml:\d+: tolerances\.plate_scale_sigma: 0\.5 is above 0\.01)")))
    fail << "plate_scale_sigma = 0.5: exit " << half.code << ": " << half.out << "\n";

  // A roi that is not the intrinsics' size: refused by --check, naming the file, line and key.
  const fs::path bad = dir / "bad-roi.toml";
  std::ofstream(bad) << replaced("roi = [0, 0, 2048, 2048]", "roi = [0, 0, 1024, 1024]");
  const ShellRun roi = sh(daemon + " --config " + bad.string() + " --check");
  if (roi.code != 1 || roi.out.find("camera[0].roi") == std::string::npos ||
      roi.out.find("are for 2048x2048") == std::string::npos)
    fail << "roi against intrinsics: exit " << roi.code << ": " << roi.out << "\n";

  // What a start opens, opened by --check: a GPIO chip that is not there, every line named; an
  // output folder that cannot be made. Refused, all at once, without "not starting" (a check).
  const fs::path nogpio = dir / "no-gpio.toml";
  std::ofstream(dir / "a-file") << "not a folder\n";
  std::ofstream(nogpio) << std::regex_replace(
      replaced("backend = \"pipe\"\nchip = \"gpiochip0\"",
               "backend = \"libgpiod\"\nchip = \"no-such-chip\""),
      std::regex("dir = \"[^\"]*/out\""), "dir = \"" + (dir / "a-file" / "out").string() + "\"");
  const ShellRun gpio = sh(daemon + " --config " + nogpio.string() + " --check");
  for (const char* want :
       {"GPIO foot_switch: cannot open chip 'no-such-chip'",
        "GPIO lamp_ready: cannot open chip 'no-such-chip'",
        "(output.dir): cannot create:", "a-file is not a folder", "REFUSED (3 problem(s)"})
    if (gpio.code != 1 || gpio.out.find(want) == std::string::npos)
      fail << "--check with an absent GPIO chip: no '" << want << "' (exit " << gpio.code << "):\n"
           << gpio.out << "\n";
  if (gpio.out.find("not starting") != std::string::npos)
    fail << "--check says \"not starting\": " << gpio.out << "\n";

  // gpio watch with the configured debounce, fed through the pipe backend's FIFO; pulse; list.
  const fs::path gcfg = dir / "gpio.toml", fifo = dir / "gpio.fifo";
  std::ofstream(gcfg) << text;
  ::mkfifo(fifo.c_str(), 0600);
  const int wfd = ::open(fifo.c_str(), O_RDWR | O_CLOEXEC);
  std::thread presser([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(700));
    // Two presses and releases; each change is printed with the configured debounce applied.
    const std::pair<const char*, int> edges[] = {{"foot_switch 1\n", 2},
                                                 {"foot_switch 0\n", 100},
                                                 {"foot_switch 1\n", 100},
                                                 {"foot_switch 0\n", 100}};
    for (const auto& [l, ms] : edges) {
      // Stamped with CLOCK_MONOTONIC as the kernel stamps an edge: the watcher may read the
      // FIFO late on a loaded machine, and the debounce must judge when the edges happened.
      timespec ts{};
      ::clock_gettime(CLOCK_MONOTONIC, &ts);
      std::string line(l, std::strlen(l) - 1);
      line.append(" ")
          .append(std::to_string(std::int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec))
          .append("\n");
      if (::write(wfd, line.data(), line.size()) < 0) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(ms));
    }
  });
  const ShellRun watch = sh(cli + " gpio watch --config " + gcfg.string() + " --gpio-fifo " +
                            fifo.string() + " --seconds 4");
  presser.join();
  ::close(wfd);
  std::printf("%s", watch.out.c_str());
  if (watch.code != 0 ||
      watch.out.find("foot_switch (line 17, debounce 10 ms)") == std::string::npos ||
      watch.out.find("foot_switch    ACTIVE") == std::string::npos ||
      watch.out.find("foot_switch    released") == std::string::npos)
    fail << "gpio watch: exit " << watch.code << ":\n" << watch.out << "\n";
  const ShellRun pulse = sh(cli + " gpio pulse lamp_ready --ms 20 --config " + gcfg.string() +
                            " --gpio-fifo " + fifo.string());
  if (pulse.code != 0 || pulse.out.find("lamp_ready: on for 20 ms") == std::string::npos)
    fail << "gpio pulse: " << pulse.out << "\n";
  const ShellRun nope =
      sh(cli + " gpio pulse buzzer --config " + gcfg.string() + " --gpio-fifo " + fifo.string());
  if (nope.code != 1 || nope.out.find("no [[gpio.output]] with role 'buzzer'") == std::string::npos)
    fail << "gpio pulse of an output not configured: " << nope.out << "\n";
  fs::create_directories(dir / "nodev");
  const ShellRun list = sh(cli + " gpio list --dev " + (dir / "nodev").string());
  if (list.code != 1 || list.out.find("no GPIO chips") == std::string::npos)
    fail << "gpio list without chips: " << list.out << "\n";

  return fail.str();
}

TEST(RigTools, CheckRefusalsAndGpioToolsNeedNoCamera) {
  spancal::testing::TempDir dir;
  const std::string text = twoCameraConfig(dir.path());
  std::ofstream(dir.path() / "spancald.toml") << text;
  const ShellRun ok = sh(std::string(SPANCALD_BIN) + " --config " +
                         (dir.path() / "spancald.toml").string() + " --check");
  ASSERT_EQ(ok.code, 0) << "the unchanged configuration must pass --check:\n" << ok.out;
  ASSERT_NE(ok.out.find(": OK (2 cameras"), std::string::npos) << ok.out;
  const std::string fail = checkRefusalsAndGpioTools(dir.path(), text);
  EXPECT_TRUE(fail.empty()) << fail;
}

TEST(RigTools, CamerasConfigInitCheckAndTheImageSizeRefusal) {
  const fs::path dir =
      fs::temp_directory_path() / ("spancal-rig-tools-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto r = acquire::testing::run_in_netns(
      2, [&] { return camerasAndConfigInit(dir); }, 120);
  if (r.skipped) SPANCAL_CANNOT_RUN(r.text);
  EXPECT_TRUE(r.text.empty()) << r.text;
  if (r.text.empty()) fs::remove_all(dir);
}

TEST(RigTools, VersionsAndHelp) {
  const ShellRun d = sh(std::string(SPANCALD_BIN) + " --version");
  EXPECT_EQ(d.code, 0);
  EXPECT_EQ(d.out.rfind("spancald ", 0), 0u) << d.out;
  const ShellRun h = sh(std::string(SPANCALD_BIN) + " --help");
  EXPECT_NE(h.out.find("/etc/spancald/spancald.toml"), std::string::npos) << h.out;
}

}  // namespace
}  // namespace spancal
