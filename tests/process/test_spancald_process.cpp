// The spancald binary as its own process, as it runs on site: GigE Vision fake cameras served
// by this test over real GVCP/GVSP, each on its own 127.0.0.x inside a network namespace the
// test creates, every fake showing its rendered view of the circle grid (DemoRig) while the
// target is where that camera sees it; the operator's start button and foot switch written
// into the FIFO of the pipe GPIO backend; requests through the control socket.
//
// One scenario, in order (each step needs the state the previous one left):
//   1. a whole method-R session to a committed revision 1, within 5σ of the rig;
//   2. kill -9 in the middle of a second session, restart: revision 1 byte-for-byte;
//   3. a third session killed -9 the moment its commit creates its first file (inotify),
//      restart: the current pair is revision 1 unchanged or revision 2 whole (checksums,
//      both files the same revision), no temporary left;
//   4. SIGTERM ends the restarted service cleanly (exit 0, socket removed) within the
//      unit's stop timeout (systemd's default 90 s: the unit sets none).
#include <arv.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/inotify.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "acquire/clock.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "daemon/common/commit_store.hpp"
#include "daemon/spancald/demo_rig.hpp"
#include "tests/acquire/netns.hpp"
#include "tests/daemon/control_client.hpp"
#include "tests/support/sigma_check.hpp"

extern char** environ;

namespace spancal::daemon {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr int kCameras = 3;

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The running spancald: spawned with its own log file, killed or stopped by the test.
class Spancald {
 public:
  Spancald(const fs::path& config, const fs::path& fifo, const fs::path& log) {
    const std::string c = config.string(), f = fifo.string();
    std::vector<std::string> args = {SPANCALD_BIN,  "--config", c, "--gpio-fifo", f,
                                     "--log-level", "info"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    if (posix_spawn(&pid_, SPANCALD_BIN, &fa, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  ~Spancald() {
    if (pid_ > 0) kill9();
  }
  pid_t pid() const { return pid_; }
  void kill9() {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  // SIGTERM; the exit status (-1: not exited within `limit`) and how long it took.
  std::pair<int, double> terminate(std::chrono::seconds limit) {
    const auto t0 = Clock::now();
    ::kill(pid_, SIGTERM);
    int status = 0;
    while (Clock::now() - t0 < limit) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status),
                std::chrono::duration<double>(Clock::now() - t0).count()};
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return {-1, std::chrono::duration<double>(Clock::now() - t0).count()};
  }
  bool alive() const { return pid_ > 0 && ::waitpid(pid_, nullptr, WNOHANG) == 0; }

 private:
  pid_t pid_ = -1;
};

// What the scenario needs at hand: the rig, the files, the FIFO's write end.
struct Site {
  fs::path dir, config, fifo, log, out;
  std::unique_ptr<DemoRig> rig;
  int fifo_fd = -1;
  std::ostringstream fail;

  json request(const std::string& cmd, int timeout_ms = 5000) {
    spancal::testing::ControlClient c((dir / "control.sock").string());
    if (!c.connected()) return json();
    const auto l = c.request(json{{"cmd", cmd}}.dump(), timeout_ms);
    return l ? json::parse(*l, nullptr, false) : json();
  }
  json status() {
    const json a = request("status");
    return a.is_object() && a.contains("status") ? a["status"] : json();
  }
  json waitStatus(const std::function<bool(const json&)>& pred, int seconds) {
    const auto end = Clock::now() + std::chrono::seconds(seconds);
    json st = status();
    while (!(st.is_object() && pred(st)) && Clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      st = status();
    }
    return st;
  }
  bool waitReady(int seconds) {
    const auto end = Clock::now() + std::chrono::seconds(seconds);
    while (Clock::now() < end) {
      const json a = request("ping", 500);
      if (a.is_object() && a.value("ok", false)) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }
  // A press and release as a person makes it, through the FIFO: each edge held past the
  // 10 ms debounce.
  void press(const std::string& role) {
    for (const char* level : {" 1\n", " 0\n"}) {
      const std::string l = role + level;
      if (::write(fifo_fd, l.data(), l.size()) != static_cast<ssize_t>(l.size()))
        fail << "write to the GPIO FIFO failed; ";
      std::this_thread::sleep_for(std::chrono::milliseconds(40));
    }
  }
  // Start a session and take shots until `shots` were confirmed or the session left the
  // shot phases; each prompt is answered by showing the target where the service asks.
  json runShots(int shots) {
    rig->showNothing();
    // After a kill -9 a GigE camera keeps the dead process's control privilege until its
    // heartbeat times out, and the restarted service refuses a start naming the camera; the
    // operator presses start again, as here (up to 4 times, 8 s apart).
    json st;
    for (int attempt = 0; attempt < 4; ++attempt) {
      press("start");
      st = waitStatus([](const json& j) { return j["phase"] != "idle"; }, 8);
      if (!st.is_null() && st["phase"] != "idle") break;
      std::printf("process test: start refused (attempt %d): %s\n", attempt + 1,
                  st.is_null() ? "no status" : st.value("message", std::string()).c_str());
    }
    if (st.is_null() || st["phase"] == "idle") {
      fail << "the session did not start: " << st.dump() << "; ";
      return st;
    }
    return runShotsNoStart(shots);
  }
  // Shots of the session in progress: `shots` confirmations (retakes included).
  json runShotsNoStart(int shots) {
    json st;
    for (int n = 0; n < shots; ++n) {
      st = waitStatus([](const json& j) { return j["phase"] != "capturing"; }, 60);
      if (st["phase"] != "waiting-confirm") break;
      rig->show(st["placement"].get<int>() - 1, st["group"].get<std::string>());
      const std::string before = st["message"];
      std::this_thread::sleep_for(std::chrono::milliseconds(80));  // past the hold-off
      press("foot_switch");
      waitStatus(
          [&](const json& j) { return j["phase"] != "waiting-confirm" || j["message"] != before; },
          60);
    }
    return status();
  }
};

std::string shell(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return out;
  char b[4096];
  size_t n = 0;
  while ((n = std::fread(b, 1, sizeof b, p)) > 0) out.append(b, n);
  ::pclose(p);
  return out;
}

struct GvFake {
  ArvGvFakeCamera* gv = nullptr;
  const DemoRig* rig = nullptr;
  int camera = 0;
};

void fillFromRig(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat) {
  auto* f = static_cast<GvFake*>(data);
  size_t size = 0;
  auto* p = static_cast<std::uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &size)));
  // The buffer's geometry is written after the fill: the size is the camera's ROI, which the
  // configuration sets to the intrinsics' size.
  const auto& k = f->rig->session().cameras[static_cast<std::size_t>(f->camera)].intrinsics;
  const int w = k.width, h = k.height;
  // Aravis 0.8.26 reports the data size as 0 inside a user fill (set after it); the buffer is
  // the camera's payload, w x h bytes for the Mono8 the service asks for.
  if (p && (size == 0 || size >= static_cast<size_t>(w) * static_cast<size_t>(h)))
    f->rig->fill(f->camera, p, w, h);
}

// The rig's configuration, its cameras found by address over GigE Vision.
std::string siteConfig(const DemoRig& rig, const fs::path& dir) {
  std::string t = rig.configText(dir);
  for (int i = 0; i < kCameras; ++i) {
    const auto& c = rig.session().cameras[static_cast<std::size_t>(i)];
    const std::string serial = "serial = \"SN-" + c.name + "\"\n";
    const auto at = t.find(serial);
    if (at == std::string::npos) return "";
    t.replace(at, serial.size(),
              "selector = \"ip:127.0.0." + std::to_string(2 + i) + "\"\nroi = [0, 0, " +
                  std::to_string(c.intrinsics.width) + ", " + std::to_string(c.intrinsics.height) +
                  "]\npacket_socket = false\npacket_size = 1400\n");
  }
  // 1.3 MB frames over loopback from fakes inside this (shared, loaded) machine: give a frame
  // more than the 50 ms a real GigE link needs before its set is closed incomplete.
  const std::string trigger = "[trigger]\nmode = \"software\"\n";
  const auto at = t.find(trigger);
  if (at == std::string::npos) return "";
  t.insert(at + trigger.size(), "set_window_ms = 1000\nset_timeout_ms = 2000\n");
  const std::string holdoff = "confirm_holdoff_ms = 50\n";
  const auto h = t.find(holdoff);
  if (h != std::string::npos) t.insert(h + holdoff.size(), "frame_timeout_ms = 4000\n");
  return t;
}

bool hasTemporaries(const fs::path& out) {
  for (const auto& e : fs::recursive_directory_iterator(out))
    if (e.path().filename().string().find(".tmp") != std::string::npos) return true;
  return false;
}

std::string scenario(const fs::path& dir) {
  Site s;
  s.dir = dir;
  s.config = dir / "spancald.toml";
  s.fifo = dir / "gpio.fifo";
  s.log = dir / "spancald.log";
  s.out = dir / "extrinsics";
  DemoRigOptions o;
  o.cameras = kCameras;
  o.placements = 3;
  o.seed = 3;
  s.rig = std::make_unique<DemoRig>(dir, o);
  s.rig->showNothing();

  std::vector<std::unique_ptr<GvFake>> fakes;
  for (int i = 0; i < kCameras; ++i) {
    auto f = std::make_unique<GvFake>();
    const std::string ip = "127.0.0." + std::to_string(2 + i);
    f->gv = arv_gv_fake_camera_new(ip.c_str(), ("SN-cam" + std::to_string(i + 1)).c_str());
    if (!f->gv || !arv_gv_fake_camera_is_running(f->gv))
      return "GV fake on " + ip + " did not start";
    f->rig = s.rig.get();
    f->camera = i;
    ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(f->gv);
    arv_fake_camera_set_fill_pattern(fake, &fillFromRig, f.get());
    arv_fake_camera_set_trigger_frequency(fake, 1000.0);
    fakes.push_back(std::move(f));
  }
  const std::string config = siteConfig(*s.rig, dir);
  if (config.empty()) return "could not point the configuration at the GV fakes";
  std::ofstream(s.config) << config;
  if (::mkfifo(s.fifo.c_str(), 0600) != 0) return "mkfifo failed";
  s.fifo_fd = ::open(s.fifo.c_str(), O_RDWR | O_CLOEXEC);  // never blocks, survives restarts

  const fs::path json_file = s.out / kExtrinsicsJson, yaml_file = s.out / kExtrinsicsYaml;
  const GroundTruth& truth = s.rig->truth();
  {
    // 1. A whole session through the socket and the FIFO to a committed file.
    Spancald d(s.config, s.fifo, s.log);
    if (!s.waitReady(30)) return "spancald did not answer on its socket; log:\n" + readAll(s.log);
    const json st0 = s.status();
    if (!st0["unavailable_cameras"].empty())
      return "cameras unavailable at start: " + st0["unavailable_cameras"].dump();
    // The client as an operator runs it, against this real service: `spancal watch` for the
    // whole session, `spancal status` after two shots and after the commit.
    std::string watch_out, status_mid, status_end;
    std::thread watcher([&] {
      watch_out =
          shell(std::string(SPANCAL_CLI) + " watch --socket " + (dir / "control.sock").string());
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // watch connected first
    s.runShots(2);
    status_mid =
        shell(std::string(SPANCAL_CLI) + " status --socket " + (dir / "control.sock").string());
    s.runShotsNoStart(100);
    const json st = s.waitStatus([](const json& j) { return j["phase"] == "idle"; }, 120);
    watcher.join();
    status_end =
        shell(std::string(SPANCAL_CLI) + " status --socket " + (dir / "control.sock").string());
    if (const char* cap = std::getenv("SPANCAL_CAPTURE_DIR")) {
      std::ofstream(fs::path(cap) / "watch.txt") << watch_out;
      std::ofstream(fs::path(cap) / "status-mid.txt") << status_mid;
      std::ofstream(fs::path(cap) / "status-end.txt") << status_end;
    }
    if (watch_out.find("ended: committed (revision 1)") == std::string::npos ||
        watch_out.find('{') != std::string::npos)
      s.fail << "spancal watch against the service:\n" << watch_out << "\n";
    if (status_mid.find(" of 3") == std::string::npos ||
        status_mid.find("next: ") == std::string::npos)
      s.fail << "spancal status mid-session:\n" << status_mid << "\n";
    if (status_end.find("committed: revision 1 of session") == std::string::npos)
      s.fail << "spancal status after the commit:\n" << status_end << "\n";
    if (!st["committed"].is_object() || st["committed"].value("revision", 0) != 1)
      return "session 1 not committed: " + st.dump() + "\nlog:\n" + readAll(s.log);
    const ExtrinsicsSolution got = readExtrinsicsJson(json_file);
    for (std::size_t k = 1; k < truth.cameras.size(); ++k) {
      for (const auto& c : got.cameras) {
        if (c.camera != truth.cameras[k]) continue;
        // Within 5σ of its own 1σ (sigma_check.hpp); the 1σ measured on this rig 0.0135 /
        // 0.0224 mm, 1.90 / 1.85″ (cam2 / cam3), its band ×3 either way.
        s.fail << spancal::testing::errorBeyondSigma(truth.T_base_cam[k], c,
                                                     {5, 0.005, 0.06, 0.6, 6});
      }
    }
    // 2. kill -9 in the middle of the next session.
    const json mid = s.runShots(3);
    if (mid["phase"] == "idle") s.fail << "session 2 ended before the kill: " << mid.dump() << "; ";
    d.kill9();
  }
  const std::string json1 = readAll(json_file), yaml1 = readAll(yaml_file);
  {
    Spancald d(s.config, s.fifo, s.log);
    if (!s.waitReady(30)) return "spancald did not restart after kill -9; log:\n" + readAll(s.log);
    if (readAll(json_file) != json1 || readAll(yaml_file) != yaml1)
      s.fail << "kill -9 mid-session changed the committed files; ";
    const json st = s.status();
    if (st["committed"].value("revision", 0) != 1)
      s.fail << "after restart the committed revision is " << st["committed"].dump() << "; ";

    // 3. A whole session, killed -9 the moment the commit creates its first file.
    const int in = ::inotify_init1(IN_CLOEXEC);
    ::inotify_add_watch(in, s.out.c_str(), IN_CREATE | IN_MOVED_TO);
    ::inotify_add_watch(in, (s.out / "history").c_str(), IN_CREATE | IN_MOVED_TO);
    std::atomic<bool> killed{false}, give_up{false};
    std::thread killer([&, pid = d.pid()] {
      char buf[4096];
      while (!give_up) {
        pollfd p{in, POLLIN, 0};
        if (::poll(&p, 1, 50) > 0 && ::read(in, buf, sizeof buf) > 0) {
          ::kill(pid, SIGKILL);
          killed = true;
          return;
        }
      }
    });
    s.runShots(100);
    const auto end = Clock::now() + std::chrono::seconds(120);
    while (!killed && Clock::now() < end)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    give_up = true;
    killer.join();
    d.kill9();
    ::close(in);
    if (!killed) s.fail << "the third session never reached its commit; ";
  }
  std::string after_commit_kill;
  {
    Spancald d(s.config, s.fifo, s.log);
    if (!s.waitReady(30))
      return "spancald did not restart after the commit kill; log:\n" + readAll(s.log);
    const std::string j = readAll(json_file), y = readAll(yaml_file);
    if (j == json1 && y == yaml1) {
      after_commit_kill = "revision 1 unchanged";
    } else {
      try {
        const CommitRecord rj = verifyCommittedFile(json_file);
        const CommitRecord ry = verifyCommittedFile(yaml_file);
        if (rj.revision != 2 || ry.revision != 2)
          s.fail << "after the commit kill: json revision " << rj.revision << ", yaml "
                 << ry.revision << "; ";
        after_commit_kill = "revision 2 whole";
      } catch (const std::exception& e) {
        s.fail << "after the commit kill a committed file is damaged: " << e.what() << "; ";
      }
    }
    if (hasTemporaries(s.out)) s.fail << "temporary files left in " << s.out << "; ";
    const json st = s.status();
    std::printf("process test: kill -9 during the commit left %s (service reports revision %s)\n",
                after_commit_kill.c_str(),
                st["committed"].value("revision", json()).dump().c_str());

    // 4. SIGTERM, with a session in progress.
    s.runShots(2);
    const auto [code, seconds] = d.terminate(std::chrono::seconds(90));
    std::printf("process test: SIGTERM -> exit %d after %.3f s\n", code, seconds);
    std::fflush(stdout);
    if (code != 0) s.fail << "SIGTERM: exit status " << code << " after " << seconds << " s; ";
    if (fs::exists(dir / "control.sock")) s.fail << "the control socket was left behind; ";
  }
  for (auto& f : fakes) g_object_unref(f->gv);
  if (s.fail.str().empty()) return "";
  const std::string log = readAll(s.log);
  return s.fail.str() + "\nlog (tail):\n" + log.substr(log.size() > 6000 ? log.size() - 6000 : 0);
}

TEST(SpancaldProcess, SessionsKillsAndStopOverGigEVisionFakes) {
  const fs::path dir =
      fs::temp_directory_path() / ("spancald-process-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto r = acquire::testing::run_in_netns(
      kCameras, [&] { return scenario(dir); }, 500);
  if (r.skipped) SPANCAL_CANNOT_RUN(r.text);
  EXPECT_TRUE(r.text.empty()) << r.text;
  if (r.text.empty()) fs::remove_all(dir);
}

}  // namespace
}  // namespace spancal::daemon
