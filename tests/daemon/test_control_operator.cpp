// The operator always gets an answer (docs/reliability.md "The operator always gets an
// answer"): the real spancald (default limits: 64 connections, 16 watchers, idle 300 s) with
// 1000 connections held by one peer — idle, trickling one byte every 3 s, or each asking to
// "watch" — and `spancal status` run while they are held, against a baseline with nothing held.
// It must answer every time; the bound here is generous (5 s, a loaded CI machine), the times
// measured are printed for the docs.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <optional>
#include <thread>
#include <vector>

#include "spancald_process.hpp"

namespace spancal::daemon {
namespace {

using spancal::testing::absentCamerasConfig;
using spancal::testing::SpancaldChild;
using spancal::testing::TempDir;
using Clock = std::chrono::steady_clock;

constexpr int kHeld = 1000;

// Non-blocking connect, retried while the listen backlog is full.
int connectTo(const std::string& path) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
  for (int tries = 0; tries < 400; ++tries) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) return fd;
    const int e = errno;
    ::close(fd);
    if (e != EAGAIN) return -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return -1;
}

struct Timing {
  int answered = 0, runs = 0;
  std::vector<double> cli_ms, socket_ms;  // `spancal status` end to end; the request alone
  std::string failure;
  double median(std::vector<double> v) const {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : v[v.size() / 2];
  }
  double worst(const std::vector<double>& v) const {
    return v.empty() ? 0 : *std::max_element(v.begin(), v.end());
  }
  std::string summary() const {
    char b[200];
    std::snprintf(b, sizeof b,
                  "answered %d of %d; spancal status median %.0f ms, slowest %.0f ms; the "
                  "request alone median %.1f ms, slowest %.1f ms",
                  answered, runs, median(cli_ms), worst(cli_ms), median(socket_ms),
                  worst(socket_ms));
    return b;
  }
};

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// `spancal status` as the operator runs it, and the same request over a fresh connection of
// this test (the service's part without starting a process), `runs` times, 100 ms apart.
Timing statusRuns(const std::string& socket, int runs) {
  Timing t;
  for (int i = 0; i < runs; ++i) {
    auto t0 = Clock::now();
    FILE* p = ::popen(
        (std::string(SPANCAL_BINARY) + " status --socket " + socket + " 2>&1").c_str(), "r");
    std::string out;
    char b[512];
    while (std::fgets(b, sizeof b, p)) out += b;
    const int st = ::pclose(p);
    t.cli_ms.push_back(msSince(t0));
    ++t.runs;
    const bool cli_ok =
        WIFEXITED(st) && WEXITSTATUS(st) == 0 && out.find("idle") != std::string::npos;
    t0 = Clock::now();
    spancal::testing::ControlClient c(socket);
    const auto a = c.connected() ? c.request(R"({"cmd":"status"})", 5000) : std::nullopt;
    t.socket_ms.push_back(msSince(t0));
    const bool socket_ok = a && a->find("\"phase\":\"idle\"") != std::string::npos;
    if (cli_ok && socket_ok)
      ++t.answered;
    else if (t.failure.empty())
      t.failure = out + "\n" + a.value_or("(no answer on the socket)");
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return t;
}

enum class Kind { Idle, Trickling, Watching };
const char* const kKindNames[] = {"idle", "trickling", "watching"};

// One service for the three kinds (its start, discovering the absent cameras, is most of the
// time): a baseline with nothing held, then 1000 of each kind in turn.
TEST(OperatorAnswered, StatusIsAnsweredWhile1000IdleTricklingOrWatchingConnectionsAreHeld) {
  rlimit r{};
  ::getrlimit(RLIMIT_NOFILE, &r);
  if (r.rlim_cur < kHeld + 200) {  // this test holds the 1000 client ends itself
    r.rlim_cur = std::min<rlim_t>(r.rlim_max, kHeld + 200);
    ::setrlimit(RLIMIT_NOFILE, &r);
  }
  TempDir dir;
  const std::string socket = (dir.path() / "control.sock").string();
  std::ofstream(dir.path() / "spancald.toml") << absentCamerasConfig(dir, socket);
  SpancaldChild d(SPANCALD_BINARY, dir.path() / "spancald.toml", dir.path() / "spancald.log");
  ASSERT_TRUE(d.answers(socket)) << d.log();
  const Timing base = statusRuns(socket, 5);
  std::printf("nothing held: %s\n", base.summary().c_str());
  EXPECT_EQ(base.answered, base.runs) << base.failure;

  for (Kind kind : {Kind::Idle, Kind::Trickling, Kind::Watching}) {
    std::vector<int> fds;
    for (int i = 0; i < kHeld; ++i) {
      const int fd = connectTo(socket);
      ASSERT_GE(fd, 0) << "connect " << i << " failed";
      if (kind == Kind::Watching) {
        const char watch[] = "{\"cmd\":\"watch\"}\n";
        [[maybe_unused]] auto n = ::send(fd, watch, sizeof watch - 1, MSG_NOSIGNAL);
      }
      fds.push_back(fd);
    }
    std::atomic<bool> stop{false};
    std::thread trickler;
    if (kind == Kind::Trickling)  // one byte on every connection every 3 s, never a newline
      trickler = std::thread([&] {
        while (!stop) {
          for (int fd : fds)
            [[maybe_unused]] auto n = ::send(fd, " ", 1, MSG_NOSIGNAL | MSG_DONTWAIT);
          for (int k = 0; k < 30 && !stop; ++k)
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
      });
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    const Timing t = statusRuns(socket, 5);
    stop = true;
    if (trickler.joinable()) trickler.join();
    for (int fd : fds) ::close(fd);
    const char* name = kKindNames[static_cast<int>(kind)];
    std::printf("%d %s connections held: %s\n", kHeld, name, t.summary().c_str());
    EXPECT_EQ(t.answered, t.runs) << name << ": " << t.failure << "\nlog:\n" << d.log();
    EXPECT_LT(t.worst(t.cli_ms), 5000) << name;
    EXPECT_TRUE(d.alive());
  }
}

}  // namespace
}  // namespace spancal::daemon
