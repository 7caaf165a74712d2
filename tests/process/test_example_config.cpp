// The shipped example (docs/examples/spancald.toml, installed as
// /usr/share/doc/spancal/examples/spancald.toml beside cam1..3.yaml) through the real programs:
// three GigE Vision fakes with the example's serials, each on its own 127.0.0.x in a network
// namespace the test makes, the example and its intrinsics copied into a temporary folder and
// only what belongs to the target machine rewritten (its folders, socket, GPIO chip, groups).
//   1. `spancald --check` passes, every camera reachable;
//   2. the same file starts: cameras up, and the panel's start input (the pipe GPIO backend)
//      starts a session with no terminal; SIGTERM ends it;
//   3. a copy that every start failure of issue 22 breaks at once (groups this system lacks, a
//      GPIO chip that is not there, the socket's folder missing, an output folder that cannot
//      be made, a camera whose image size is not its intrinsics') is refused by --check naming
//      each, without "not starting"; the start refuses it with the same words.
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
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "calib/io/intrinsics_file.hpp"
#include "tests/acquire/netns.hpp"
#include "tests/daemon/control_client.hpp"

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

std::string readAll(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Replaces every match of `re`; records a failure when there is none (the example changed).
std::string rewrite(const std::string& t, const std::string& re, const std::string& to,
                    std::ostringstream& fail) {
  if (!std::regex_search(t, std::regex(re))) fail << "the example has no match for " << re << "\n";
  return std::regex_replace(t, std::regex(re), to);
}

// The example with the target machine's parts pointed at `dir`: socket, folders, the pipe GPIO
// backend, no groups (this machine has no spancal groups), and the packet socket off (loopback).
std::string siteExample(const fs::path& dir, std::ostringstream& fail) {
  std::string t = readAll(SPANCAL_SOURCE_DIR "/docs/examples/spancald.toml");
  t = rewrite(t, "socket = \"/run/spancald/control.sock\"",
              "socket = \"" + (dir / "control.sock").string() + "\"", fail);
  t = rewrite(t, "dir = \"/var/lib/spancald/extrinsics\"",
              "dir = \"" + (dir / "extrinsics").string() + "\"", fail);
  t = rewrite(t, "dir = \"/var/lib/spancald/sessions\"",
              "dir = \"" + (dir / "sessions").string() + "\"", fail);
  t = rewrite(t, "backend = \"libgpiod\"", "backend = \"pipe\"", fail);
  t = rewrite(t, "allowed_groups = \\[\"spancal\"\\]", "allowed_groups = []", fail);
  t = rewrite(t, "\ngroup = \"spancal-read\"[^\n]*", "", fail);
  t = rewrite(t, "\npacket_size = 8192[^\n]*", "\npacket_size = 8192\npacket_socket = false", fail);
  return t;
}

struct Child {
  pid_t pid = -1;
  ~Child() { stop(SIGKILL); }
  int stop(int sig) {
    if (pid <= 0) return -1;
    ::kill(pid, sig);
    int st = 0;
    ::waitpid(pid, &st, 0);
    pid = -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  }
};

Child spawn(const std::vector<std::string>& args, const fs::path& log) {
  Child c;
  c.pid = ::fork();
  if (c.pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return c;
}

json serviceStatus(const fs::path& socket) {
  testing::ControlClient c(socket.string());
  if (!c.connected()) return json();
  const auto l = c.request(R"({"cmd":"status"})", 2000);
  const json a = l ? json::parse(*l, nullptr, false) : json();
  return a.is_object() && a.contains("status") ? a["status"] : json();
}

std::string scenario(const fs::path& dir) {
  std::ostringstream fail;
  std::vector<ArvGvFakeCamera*> fakes;
  const char* serials[] = {"40112233", "40112234", "40112235"};
  for (int i = 0; i < 3; ++i) {
    const std::string ip = "127.0.0." + std::to_string(2 + i);
    ArvGvFakeCamera* gv = arv_gv_fake_camera_new(ip.c_str(), serials[i]);
    if (!gv || !arv_gv_fake_camera_is_running(gv)) return "GV fake on " + ip + " did not start";
    fakes.push_back(gv);
  }
  for (const char* cam : {"cam1.yaml", "cam2.yaml", "cam3.yaml"})
    fs::copy_file(fs::path(SPANCAL_SOURCE_DIR) / "docs/examples" / cam, dir / cam);
  const std::string daemon = SPANCALD_BIN;
  const fs::path cfg = dir / "spancald.toml";
  const std::string site = siteExample(dir, fail);
  std::ofstream(cfg) << site;

  // 1. --check: OK, every camera opened (none "not reachable"), nothing refused.
  const ShellRun check = sh(daemon + " --config " + cfg.string() + " --check");
  std::printf("%s", check.out.c_str());
  if (check.code != 0 || check.out.find(": OK (3 cameras, 6 placements)") == std::string::npos ||
      check.out.find("not reachable") != std::string::npos)
    fail << "--check of the example (exit " << check.code << "):\n" << check.out << "\n";

  // 2. The same file starts; the start input of the panel starts a session.
  const fs::path fifo = dir / "gpio.fifo";
  ::mkfifo(fifo.c_str(), 0600);
  const int wfd = ::open(fifo.c_str(), O_RDWR | O_CLOEXEC);
  {
    Child d = spawn({daemon, "--config", cfg.string(), "--gpio-fifo", fifo.string()},
                    dir / "spancald.log");
    json st;
    for (int i = 0; i < 300 && !st.is_object(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      st = serviceStatus(dir / "control.sock");
    }
    if (!st.is_object() || !st["unavailable_cameras"].empty())
      fail << "the example did not start with its cameras: " << st.dump() << "\nlog:\n"
           << readAll(dir / "spancald.log") << "\n";
    for (const char* level : {"start 1\n", "start 0\n"}) {
      if (::write(wfd, level, std::strlen(level)) < 0) fail << "FIFO write failed\n";
      std::this_thread::sleep_for(std::chrono::milliseconds(60));
    }
    for (int i = 0; i < 100 && st.is_object() && st["phase"] == "idle"; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      st = serviceStatus(dir / "control.sock");
    }
    if (!st.is_object() || st["phase"] != "waiting-confirm" || st["lamp"] != "ready")
      fail << "the start input did not start a session: " << st.dump() << "\n";
    if (d.stop(SIGTERM) != 0) fail << "SIGTERM: not a clean exit\n";
  }
  ::close(wfd);

  // 3. Every start failure at once. cam3: intrinsics of 512x512 and no roi, so the fake's whole
  // 2048x2048 sensor (the load cannot see that; opening the camera does).
  std::ofstream(dir / "a-file") << "not a folder\n";
  std::string bad = std::regex_replace(site, std::regex("allowed_groups = \\[\\]"),
                                       "allowed_groups = [\"spancal-absent-a\"]");
  bad = std::regex_replace(bad, std::regex("mode = \"0640\""),
                           "mode = \"0640\"\ngroup = \"spancal-absent-b\"");
  bad = std::regex_replace(bad, std::regex("backend = \"pipe\"\nchip = \"gpiochip0\""),
                           "backend = \"libgpiod\"\nchip = \"no-such-chip\"");
  bad = std::regex_replace(bad, std::regex(dir.string() + "/control.sock"),
                           (dir / "no-such-folder" / "control.sock").string());
  bad = std::regex_replace(bad, std::regex(dir.string() + "/extrinsics"),
                           (dir / "a-file" / "extrinsics").string());
  CameraIntrinsics small;
  small.fx = small.fy = 600;
  small.cx = small.cy = 256;
  small.width = small.height = 512;
  std::ofstream(dir / "small.yaml") << intrinsicsToYaml(small);
  bad = std::regex_replace(bad,
                           std::regex("intrinsics = \"cam3.yaml\"\nroi = \\[0, 0, 1280, 1024\\]"),
                           "intrinsics = \"small.yaml\"");
  const fs::path bad_cfg = dir / "broken.toml";
  std::ofstream(bad_cfg) << bad;
  const ShellRun refused = sh(daemon + " --config " + bad_cfg.string() + " --check");
  std::printf("%s", refused.out.c_str());
  const std::vector<std::string> wants = {
      "control.allowed_groups[0]: no group named 'spancal-absent-a'",
      "output.group: no group named 'spancal-absent-b'",
      "control.socket: folder " + (dir / "no-such-folder").string() + " does not exist",
      "GPIO foot_switch: cannot open chip 'no-such-chip'",
      "GPIO start: cannot open chip 'no-such-chip'",
      "GPIO lamp_ready: cannot open chip 'no-such-chip'",
      "(output.dir): cannot create:",
      "camera cam3: ",
      "delivers 2048x2048 images",
      "REFUSED"};
  for (const auto& want : wants)
    if (refused.code != 1 || refused.out.find(want) == std::string::npos)
      fail << "--check of the broken example: no '" << want << "' (exit " << refused.code << ")\n";
  if (refused.out.find("not starting") != std::string::npos)
    fail << "--check says \"not starting\"\n";
  if (!fail.str().empty()) fail << "its output:\n" << refused.out << "\n";
  // The start refuses it before opening anything, with the same words for what it checks first.
  const ShellRun start = sh(daemon + " --config " + bad_cfg.string());
  for (const auto& want : {wants[0], wants[1], wants[2]})
    if (start.code != 1 ||
        start.out.find("configuration refused, not starting: ") == std::string::npos ||
        start.out.find(want) == std::string::npos)
      fail << "the start of the broken example: no '" << want << "' (exit " << start.code << "):\n"
           << start.out << "\n";
  for (auto* f : fakes) g_object_unref(f);
  return fail.str();
}

TEST(ExampleConfig, ChecksAndStartsOnGigEVisionFakesAndCheckNamesEveryStartFailure) {
  const fs::path dir =
      fs::temp_directory_path() / ("spancal-example-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto r = acquire::testing::run_in_netns(
      3, [&] { return scenario(dir); }, 150);
  if (r.skipped) SPANCAL_CANNOT_RUN(r.text);
  EXPECT_TRUE(r.text.empty()) << r.text;
  if (r.text.empty()) fs::remove_all(dir);
}

}  // namespace
}  // namespace spancal
