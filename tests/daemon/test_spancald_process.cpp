// The real spancald process (docs/reliability.md): started by the test from the built binary
// with cameras that are absent (the service starts and stays up, refusing sessions), then
// attacked through its control socket — lines with byte 0xFF and other invalid UTF-8, and
// idle connections up to and beyond its descriptor limit. It must answer every time, not
// spin, and serve `status` again at once; and `--check` must refuse what would fail at start.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "control_client.hpp"
#include "daemon_fixture.hpp"
#include "support/temp_dir.hpp"

namespace spancal::daemon {
namespace {

using nlohmann::json;
using spancal::testing::ControlClient;
using spancal::testing::TempDir;
namespace fs = std::filesystem;

std::string configWithAbsentCameras(const TempDir& dir, const std::string& control_extra = "") {
  std::string t = spancal::testing::validConfigText(dir);
  auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
  };
  // Serials no camera has; no GPIO (this machine has none); the socket under the test folder.
  replace("serial = \"S1\"", "serial = \"ABSENT-S1\"");
  replace("serial = \"S2\"", "serial = \"ABSENT-S2\"");
  replace("serial = \"S3\"", "serial = \"ABSENT-S3\"");
  const auto gpio = t.find("[gpio]");
  const auto method = t.find("[method]");
  t.erase(gpio, method - gpio);
  replace("socket = \"control.sock\"",
          "socket = \"" + (dir.path() / "control.sock").string() + "\"\n" + control_extra);
  return t;
}

class Spancald {
 public:
  // Starts the binary; `nofile` (0: inherit) caps its descriptors.
  Spancald(const TempDir& dir, const std::string& config_text, rlim_t nofile = 0)
      : dir_(dir), socket_((dir.path() / "control.sock").string()) {
    const fs::path cfg = dir.path() / "spancald.toml";
    std::ofstream(cfg) << config_text;
    log_ = dir.path() / "spancald.log";
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      if (nofile) {
        const rlimit r{nofile, nofile};
        ::setrlimit(RLIMIT_NOFILE, &r);
      }
      ::execl(SPANCALD_BINARY, "spancald", "--config", cfg.c_str(), "--log-level", "info",
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
    // Up once the socket answers a ping (discovery of the absent cameras takes a few s).
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < end && alive()) {
      ControlClient c(socket_);
      if (c.connected() && c.request(R"({"cmd":"ping"})", 2000)) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ADD_FAILURE() << "spancald did not come up; log:\n" << log();
  }
  ~Spancald() {
    if (pid_ > 0 && alive()) {
      ::kill(pid_, SIGTERM);
      for (int i = 0; i < 100 && alive(); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (alive()) ::kill(pid_, SIGKILL);
    }
    if (pid_ > 0 && status_ < 0) ::waitpid(pid_, &status_, 0);
  }
  bool alive() {
    if (status_ >= 0) return false;
    int st = 0;
    const pid_t r = ::waitpid(pid_, &st, WNOHANG);
    if (r == pid_) status_ = st;
    return r == 0;
  }
  int exitStatus() const { return status_; }
  std::string log() const {
    std::ifstream in(log_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  const std::string& socket() const { return socket_; }
  // CPU seconds (user + system) the process has used.
  double cpuSeconds() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/stat");
    std::string s((std::istreambuf_iterator<char>(in)), {});
    std::istringstream f(s.substr(s.rfind(')') + 2));
    std::string field;
    long ticks = 0;
    for (int i = 3; i <= 15 && f >> field; ++i)
      if (i == 14 || i == 15) ticks += std::stol(field);
    return static_cast<double>(ticks) / static_cast<double>(::sysconf(_SC_CLK_TCK));
  }
  pid_t pid() const { return pid_; }

 private:
  const TempDir& dir_;
  std::string socket_;
  fs::path log_;
  pid_t pid_ = -1;
  int status_ = -1;
};

// A non-blocking connect: a full listen backlog fails at once instead of blocking the test.
// A full backlog (the server not accepting at that moment) is retried for up to 0.5 s.
int connectNonBlocking(const std::string& path) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
  for (int tries = 0; tries < 100; ++tries) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) return fd;
    const int e = errno;
    ::close(fd);
    if (e != EAGAIN) return -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return -1;
}

std::string drain(int fd) {
  std::string out;
  char b[1024];
  for (ssize_t n; (n = ::recv(fd, b, sizeof b, MSG_DONTWAIT)) > 0;)
    out.append(b, static_cast<std::size_t>(n));
  return out;
}

json statusWithin(const std::string& socket, int ms) {
  ControlClient c(socket);
  if (!c.connected()) return json();
  const auto a = c.request(R"({"cmd":"status"})", ms);
  return a ? json::parse(*a) : json();
}

TEST(SpancaldProcess, ByteFFAndInvalidUtf8NeverEndTheService) {
  TempDir dir;
  Spancald d(dir, configWithAbsentCameras(dir));
  ASSERT_TRUE(d.alive());
  // The status says which cameras are missing: the service is up without them.
  const json st = statusWithin(d.socket(), 3000);
  ASSERT_TRUE(st.contains("status")) << st;
  EXPECT_EQ(st["status"]["unavailable_cameras"].size(), 3u) << st;
  const std::vector<std::string> hostile = {"{\"cmd\":\"status\xff\"}",
                                            "\xff",
                                            "{\"cmd\":\"start\",\"x\":\"\xff\xfe\"}",
                                            "{\"\xff\":1}",
                                            "\xc3\x28\xa0\xa1",
                                            std::string("{\"cmd\":\"ping\"}\x00\xff", 16),
                                            "{\"cmd\":\"export\",\"format\":\"\xff\"}",
                                            "{\"cmd\":\"\xed\xa0\x80\"}"};
  int answered = 0;
  for (int round = 0; round < 4; ++round)  // the issue saw 4 of 4 crashes
    for (const auto& line : hostile) {
      ControlClient c(d.socket());
      ASSERT_TRUE(c.connected());
      const auto a = c.request(line, 3000);
      ASSERT_TRUE(a.has_value()) << "no answer; log:\n" << d.log();
      const json j = json::parse(*a);
      EXPECT_EQ(j["ok"], false);
      ++answered;
      ASSERT_TRUE(d.alive()) << "spancald ended; log:\n" << d.log();
    }
  EXPECT_EQ(answered, 32);
  // The unknown-command path echoes what was sent: it must be valid JSON too.
  ControlClient c(d.socket());
  const auto a = c.request(R"({"cmd":"\u00ff\ud83d\ude00"})", 3000);
  ASSERT_TRUE(a.has_value());
  EXPECT_NE(json::parse(*a)["error"].get<std::string>().find("unknown command"), std::string::npos);
  EXPECT_TRUE(statusWithin(d.socket(), 3000).contains("status"));
  EXPECT_TRUE(d.alive());
}

// Idle connections beyond the connection limit: refused with the reason, no busy loop, and
// status answers as soon as they go.
TEST(SpancaldProcess, IdleConnectionsBeyondTheLimitAreRefusedWithoutSpinning) {
  TempDir dir;
  Spancald d(dir, configWithAbsentCameras(dir));  // default max_connections = 64
  ASSERT_TRUE(d.alive());
  std::vector<int> fds;
  for (int i = 0; i < 200; ++i) {
    const int fd = connectNonBlocking(d.socket());
    if (fd >= 0) fds.push_back(fd);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  int refused = 0;
  for (int fd : fds)
    if (drain(fd).find("too many connections (64 open") != std::string::npos) ++refused;
  EXPECT_GE(refused, 100) << fds.size() << " connected";
  const double cpu0 = d.cpuSeconds();
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const double cpu = d.cpuSeconds() - cpu0;
  EXPECT_LT(cpu, 0.6) << "spancald used " << cpu << " s of CPU in 2 s while connections were held";
  for (int fd : fds) ::close(fd);
  const auto t0 = std::chrono::steady_clock::now();
  json st;
  while (!st.contains("status") && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3))
    st = statusWithin(d.socket(), 1000);
  EXPECT_TRUE(st.contains("status"));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(2));
  std::printf("200 idle connections: %zu connected, %d refused with the reason, CPU %.2f s / 2 s\n",
              fds.size(), refused, cpu);
  EXPECT_TRUE(d.alive());
}

// At the process's descriptor limit (RLIMIT_NOFILE 96, connection limit above it): accept()
// fails with EMFILE. It used to leave the listening socket readable and poll() spinning at
// ~98 % CPU; now one peer is told why, accepting pauses, and status answers once they go.
TEST(SpancaldProcess, DescriptorExhaustionIsAnsweredWithoutSpinning) {
  TempDir dir;
  Spancald d(dir, configWithAbsentCameras(dir, "max_connections = 1024"), 96);
  ASSERT_TRUE(d.alive());
  std::vector<int> fds;
  for (int i = 0; i < 300; ++i) {
    const int fd = connectNonBlocking(d.socket());
    if (fd >= 0) fds.push_back(fd);
    if (i % 20 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  int told = 0;
  for (int fd : fds)
    if (drain(fd).find("out of file descriptors") != std::string::npos) ++told;
  EXPECT_GE(told, 1);
  const double cpu0 = d.cpuSeconds();
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const double cpu = d.cpuSeconds() - cpu0;
  EXPECT_LT(cpu, 0.6) << "spancald used " << cpu << " s of CPU in 2 s at its descriptor limit";
  ASSERT_TRUE(d.alive()) << d.log();
  for (int fd : fds) ::close(fd);
  const auto t0 = std::chrono::steady_clock::now();
  json st;
  while (!st.contains("status") && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5))
    st = statusWithin(d.socket(), 1000);
  EXPECT_TRUE(st.contains("status")) << d.log();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(2));
  std::printf("descriptor limit 96, 300 connects: %zu connected, %d told why, CPU %.2f s / 2 s\n",
              fds.size(), told, cpu);
  EXPECT_TRUE(d.alive());
}

// `spancald --check` refuses what would fail at start, naming the key.
TEST(SpancaldProcess, CheckRefusesWhatWouldFailAtStart) {
  TempDir dir;
  const std::string good = configWithAbsentCameras(dir);
  auto check = [&](const std::string& text) {
    std::ofstream(dir.path() / "check.toml") << text;
    const std::string cmd = std::string(SPANCALD_BINARY) + " --check --config " +
                            (dir.path() / "check.toml").string() + " 2>&1";
    FILE* p = ::popen(cmd.c_str(), "r");
    std::string out;
    char b[512];
    while (std::fgets(b, sizeof b, p)) out += b;
    const int st = ::pclose(p);
    return std::make_pair(WEXITSTATUS(st), out);
  };
  auto edited = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  EXPECT_EQ(check(good).first, 0) << check(good).second;
  const std::string sock = "socket = \"" + (dir.path() / "control.sock").string() + "\"";
  auto r = check(edited(sock, "socket = \"" + (dir.path() / "no-such-dir/c.sock").string() + "\""));
  EXPECT_EQ(r.first, 1);
  EXPECT_NE(r.second.find("control.socket: folder"), std::string::npos) << r.second;
  r = check(edited(sock, "socket = \"/tmp/" + std::string(120, 's') + "\""));
  EXPECT_EQ(r.first, 1);
  EXPECT_NE(r.second.find("control.socket: path is 125 bytes"), std::string::npos) << r.second;
  r = check(edited("dir = \"sessions\"", "dir = \".\""));
  EXPECT_EQ(r.first, 1);
  EXPECT_NE(r.second.find("sessions.dir: sessions.dir ("), std::string::npos) << r.second;
  EXPECT_NE(r.second.find("contains output.dir"), std::string::npos) << r.second;
}

// The client against a service that accepts and never answers (as a stuck or overloaded one
// did): it gives up after its 10 s answer timeout with a message, instead of hanging.
TEST(SpancalClient, GivesUpOnASilentServiceAfterItsTimeout) {
  TempDir dir;
  const std::string path = (dir.path() / "silent.sock").string();
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::listen(fd, 4), 0);
  const auto t0 = std::chrono::steady_clock::now();
  const std::string cmd = std::string(SPANCAL_BINARY) + " status --socket " + path + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  char b[512];
  while (std::fgets(b, sizeof b, p)) out += b;
  const int st = ::pclose(p);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ::close(fd);
  EXPECT_NE(WEXITSTATUS(st), 0);
  EXPECT_NE(out.find("no answer from spancald within 10 s"), std::string::npos) << out;
  EXPECT_GE(s, 9.5);
  EXPECT_LT(s, 15);
}

}  // namespace
}  // namespace spancal::daemon
