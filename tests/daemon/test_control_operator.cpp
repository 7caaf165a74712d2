// The operator always gets an answer (docs/reliability.md "The operator always gets an
// answer"): the real spancald (default limits: 64 connections, 16 watchers, idle 300 s) with
// 1000 connections held by one peer — idle, trickling one byte every 3 s, or each asking to
// "watch" — and `spancal status` run while they are held. It must answer every time; the bound
// here is generous (5 s, a loaded CI machine), the times measured are printed for the docs.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <algorithm>
#include <atomic>
#include <cstring>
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
  double worst_ms = 0;
  std::string failure;
};

// `spancal status` as the operator runs it, `runs` times, 200 ms apart.
Timing statusRuns(const std::string& socket, int runs) {
  Timing t;
  for (int i = 0; i < runs; ++i) {
    const auto t0 = Clock::now();
    FILE* p = ::popen(
        (std::string(SPANCAL_BINARY) + " status --socket " + socket + " 2>&1").c_str(), "r");
    std::string out;
    char b[512];
    while (std::fgets(b, sizeof b, p)) out += b;
    const int st = ::pclose(p);
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    ++t.runs;
    t.worst_ms = std::max(t.worst_ms, ms);
    if (WIFEXITED(st) && WEXITSTATUS(st) == 0 && out.find("idle") != std::string::npos)
      ++t.answered;
    else if (t.failure.empty())
      t.failure = out;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return t;
}

enum class Kind { Idle, Trickling, Watching };

class OperatorAnswered : public ::testing::TestWithParam<Kind> {};

TEST_P(OperatorAnswered, StatusIsAnsweredWhile1000ConnectionsAreHeld) {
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

  std::vector<int> fds;
  for (int i = 0; i < kHeld; ++i) {
    const int fd = connectTo(socket);
    ASSERT_GE(fd, 0) << "connect " << i << " failed";
    if (GetParam() == Kind::Watching) {
      const char watch[] = "{\"cmd\":\"watch\"}\n";
      [[maybe_unused]] auto n = ::send(fd, watch, sizeof watch - 1, MSG_NOSIGNAL);
    }
    fds.push_back(fd);
  }
  std::atomic<bool> stop{false};
  std::thread trickler;
  if (GetParam() == Kind::Trickling)
    trickler = std::thread([&] {
      while (!stop) {
        for (int fd : fds)
          [[maybe_unused]] auto n = ::send(fd, " ", 1, MSG_NOSIGNAL | MSG_DONTWAIT);
        for (int k = 0; k < 30 && !stop; ++k)
          std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    });
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const Timing t = statusRuns(socket, 10);
  stop = true;
  if (trickler.joinable()) trickler.join();
  for (int fd : fds) ::close(fd);
  const char* name[] = {"idle", "trickling", "watching"};
  std::printf("%d %s connections held: spancal status answered %d of %d, slowest %.0f ms\n", kHeld,
              name[static_cast<int>(GetParam())], t.answered, t.runs, t.worst_ms);
  EXPECT_EQ(t.answered, t.runs) << t.failure << "\nlog:\n" << d.log();
  EXPECT_LT(t.worst_ms, 5000);
  EXPECT_TRUE(d.alive());
}

std::string kindName(const ::testing::TestParamInfo<Kind>& p) {
  switch (p.param) {
    case Kind::Idle:
      return "Idle";
    case Kind::Trickling:
      return "Trickling";
    case Kind::Watching:
      return "Watching";
  }
  return "unknown";
}

INSTANTIATE_TEST_SUITE_P(Held, OperatorAnswered,
                         ::testing::Values(Kind::Idle, Kind::Trickling, Kind::Watching), kindName);

}  // namespace
}  // namespace spancal::daemon
