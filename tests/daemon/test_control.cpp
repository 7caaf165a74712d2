// Control socket: JSON lines, peer credentials, malformed and oversized messages; and the
// sd_notify protocol against a datagram socket standing in for systemd.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "control_client.hpp"
#include "daemon/spancald/control_server.hpp"
#include "daemon/spancald/notify.hpp"
#include "support/cannot_run.hpp"
#include "support/temp_dir.hpp"

namespace spancal::daemon {
namespace {

using nlohmann::json;
using spancal::testing::ControlClient;
using spancal::testing::TempDir;

struct Server {
  TempDir dir;
  ControlConfig cfg;
  std::unique_ptr<ControlServer> server;
  explicit Server(std::size_t max_bytes = 1024) {
    cfg.socket = dir.path() / "control.sock";
    cfg.max_message_bytes = max_bytes;
    server = std::make_unique<ControlServer>(cfg, [](const json& req, const PeerCredentials& p) {
      if (req["cmd"] == "echo")
        return json{{"ok", true}, {"echo", req.value("text", "")}, {"uid", p.uid}};
      if (req["cmd"] == "throw") throw std::runtime_error("handler failed on purpose");
      return json{{"ok", false}, {"error", "unknown command"}};
    });
  }
  std::string path() const { return cfg.socket.string(); }
};

json parse(const std::optional<std::string>& s) {
  EXPECT_TRUE(s.has_value());
  return s ? json::parse(*s) : json();
}

TEST(ControlServer, AnswersJsonLinesAndSetsTheSocketMode) {
  Server s;
  struct stat st {};
  ASSERT_EQ(::stat(s.path().c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 0777, 0660u);
  ControlClient c(s.path());
  ASSERT_TRUE(c.connected());
  const json a = parse(c.request(R"({"cmd":"echo","text":"hi"})"));
  EXPECT_EQ(a["ok"], true);
  EXPECT_EQ(a["echo"], "hi");
  EXPECT_EQ(a["uid"], ::getuid());
  // Two requests in one write, answered in order.
  ASSERT_TRUE(c.send("{\"cmd\":\"echo\",\"text\":\"1\"}\n{\"cmd\":\"echo\",\"text\":\"2\"}\n"));
  EXPECT_EQ(parse(c.line())["echo"], "1");
  EXPECT_EQ(parse(c.line())["echo"], "2");
}

TEST(ControlServer, MalformedAndOversizedMessagesGetAnErrorAndTheConnectionStays) {
  Server s(1024);
  ControlClient c(s.path());
  for (const char* bad :
       {"not json", "[1,2,3]", "{\"cmd\": 5}", "{\"text\":\"no cmd\"}", "{\"cmd\":"}) {
    const json a = parse(c.request(bad));
    EXPECT_EQ(a["ok"], false) << bad;
    EXPECT_NE(a["error"].get<std::string>().find("malformed"), std::string::npos) << bad;
  }
  // A 100 kB line, sent in pieces, then a good request on the same connection.
  const std::string big = "{\"cmd\":\"echo\",\"text\":\"" + std::string(100'000, 'x') + "\"}";
  ASSERT_TRUE(c.send(big.substr(0, 50'000)));
  ASSERT_TRUE(c.send(big.substr(50'000) + "\n"));
  const json a = parse(c.line());
  EXPECT_NE(a["error"].get<std::string>().find("message too long: more than 1024 bytes"),
            std::string::npos);
  EXPECT_FALSE(c.line(300).has_value()) << "only one error per oversized line";
  EXPECT_EQ(parse(c.request(R"({"cmd":"echo","text":"still here"})"))["echo"], "still here");
  EXPECT_EQ(parse(c.request(R"({"cmd":"throw"})"))["error"], "handler failed on purpose");
  // Binary garbage with NUL bytes.
  ASSERT_TRUE(c.send(std::string("\x00\xff\xfe\x01\n", 5)));
  EXPECT_EQ(parse(c.line())["ok"], false);
  // Other clients unaffected throughout.
  ControlClient d(s.path());
  EXPECT_EQ(parse(d.request(R"({"cmd":"echo","text":"other"})"))["echo"], "other");
  const auto n = s.server->counters();
  EXPECT_EQ(n.oversized, 1u);
  EXPECT_GE(n.malformed, 6u);
}

TEST(ControlServer, PeerRule) {
  ControlConfig cfg;
  cfg.allowed_uids = {1001};
  cfg.allowed_gids = {2000};
  const uid_t me = 999;
  EXPECT_TRUE(peerAllowed({1, 0, 5, {}}, cfg, me));        // root
  EXPECT_TRUE(peerAllowed({1, 999, 5, {}}, cfg, me));      // the service's own user
  EXPECT_TRUE(peerAllowed({1, 1001, 5, {}}, cfg, me));     // listed user
  EXPECT_TRUE(peerAllowed({1, 1500, 2000, {}}, cfg, me));  // listed group
  EXPECT_FALSE(peerAllowed({1, 1500, 5, {}}, cfg, me));
}

TEST(ControlServer, PeerWithTheWrongUidIsRefused) {
  if (::geteuid() != 0) SPANCAL_CANNOT_RUN("needs root: it connects as uid 65534 (setuid)");
  Server s;
  // Let the child reach the socket through the file system; the uid check must stop it.
  ::chmod(s.dir.path().c_str(), 0777);
  ::chmod(s.path().c_str(), 0666);
  // A child process that drops to uid/gid 65534 (nobody) and connects.
  int p[2];
  ASSERT_EQ(::pipe(p), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(3);
    ControlClient c(s.path());
    // The refusal comes unasked, before any request.
    const auto a = c.connected() ? c.line() : std::nullopt;
    const std::string out = a ? *a : std::string("(no answer)");
    [[maybe_unused]] auto n = ::write(p[1], out.data(), out.size());
    ::_exit(0);
  }
  ::close(p[1]);
  std::string got;
  char b[512];
  for (ssize_t n; (n = ::read(p[0], b, sizeof b)) > 0;) got.append(b, static_cast<std::size_t>(n));
  ::close(p[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  EXPECT_NE(got.find("permission denied: uid 65534"), std::string::npos) << got;
  EXPECT_EQ(s.server->counters().refused_peers, 1u);
  // The service is unaffected.
  ControlClient c(s.path());
  EXPECT_EQ(parse(c.request(R"({"cmd":"echo","text":"ok"})"))["echo"], "ok");
}

TEST(ControlServer, WatchersReceiveBroadcastEvents) {
  Server s;
  ControlClient w(s.path());
  EXPECT_EQ(parse(w.request(R"({"cmd":"watch"})"))["watching"], true);
  ControlClient other(s.path());
  s.server->broadcast({{"event", "placement"}, {"k", 1}});
  EXPECT_EQ(parse(w.line())["k"], 1);
  EXPECT_FALSE(other.line(200).has_value()) << "a non-watcher got an event";
}

// --- sd_notify ---

struct FakeSystemd {
  TempDir dir;
  int fd = -1;
  FakeSystemd() {
    fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    const std::string p = (dir.path() / "notify").string();
    std::strncpy(a.sun_path, p.c_str(), sizeof a.sun_path - 1);
    EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    ::setenv("NOTIFY_SOCKET", p.c_str(), 1);
  }
  ~FakeSystemd() {
    ::close(fd);
    ::unsetenv("NOTIFY_SOCKET");
    ::unsetenv("WATCHDOG_USEC");
    ::unsetenv("WATCHDOG_PID");
  }
  std::optional<std::string> next(int timeout_ms = 2000) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return std::nullopt;
    char b[4096];
    const ssize_t n = ::recv(fd, b, sizeof b, 0);
    return n > 0 ? std::optional<std::string>(std::string(b, static_cast<std::size_t>(n)))
                 : std::nullopt;
  }
};

TEST(Notify, ReadyStatusAndStopping) {
  FakeSystemd sd;
  SystemdNotifier n;
  EXPECT_TRUE(n.enabled());
  EXPECT_FALSE(n.watchdogPeriod().has_value());
  n.ready("3 cameras, idle");
  EXPECT_EQ(sd.next(), "READY=1\nSTATUS=3 cameras, idle");
  n.status("placement 2 of 6");
  EXPECT_EQ(sd.next(), "STATUS=placement 2 of 6");
  n.stopping();
  EXPECT_EQ(sd.next(), "STOPPING=1");
}

TEST(Notify, WatchdogPingsAtHalfTheRequestedInterval) {
  FakeSystemd sd;
  ::setenv("WATCHDOG_USEC", "200000", 1);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  using Clock = std::chrono::steady_clock;
  const auto made_before = Clock::now();
  SystemdNotifier n;
  const auto made_after = Clock::now();
  ASSERT_TRUE(n.watchdogPeriod().has_value());
  const auto period = *n.watchdogPeriod();
  EXPECT_EQ(period.count(), 100000);
  std::atomic<int> received{0};
  const auto start = Clock::now();
  std::thread rx([&] {
    while (Clock::now() - start < std::chrono::milliseconds(1150))
      if (auto m = sd.next(200); m && *m == "WATCHDOG=1") ++received;
  });
  // Not within the clock's resolution of the construction (a call there would return the
  // whole period too, without pinging).
  std::this_thread::sleep_for(std::chrono::milliseconds(1));
  // Called far more often than it pings, as the service loop calls it when jobs wake it: the
  // notifier alone decides when to ping. Each call is bracketed by the clock, so the notifier's
  // own reading of it (and its last ping's) lies inside a known window.
  struct Call {
    Clock::time_point before, after;
    std::chrono::microseconds wait;
  };
  std::vector<Call> calls;
  while (Clock::now() - start < std::chrono::seconds(1)) {
    const auto before = Clock::now();
    const auto wait = n.watchdogIfDue();
    calls.push_back({before, Clock::now(), wait});
    std::this_thread::sleep_for(
        std::min<std::chrono::microseconds>(wait, std::chrono::milliseconds(1)));
  }
  rx.join();
  // Where the last ping was made: between these two instants (first: the construction).
  Clock::time_point ping_before = made_before, ping_after = made_after;
  int pings = 0;
  const auto slack = std::chrono::microseconds(1);  // the notifier truncates to microseconds
  for (std::size_t i = 0; i < calls.size(); ++i) {
    const Call& c = calls[i];
    if (c.wait == period) {
      // Pinged: never before the period since the last ping.
      EXPECT_GE(c.after - ping_before, period) << "call " << i << " pinged early";
      ping_before = c.before, ping_after = c.after;
      ++pings;
      continue;
    }
    // Not pinged: it was not due, and it said how long until it is.
    EXPECT_LT(c.before - ping_after, period) << "call " << i << " was due and did not ping";
    const auto since_min =
        std::chrono::duration_cast<std::chrono::microseconds>(c.before - ping_after);
    const auto since_max =
        std::chrono::duration_cast<std::chrono::microseconds>(c.after - ping_before);
    EXPECT_LE(c.wait, period - since_min + slack) << "call " << i;
    EXPECT_GE(c.wait, period - since_max - slack) << "call " << i;
  }
  // 10 pings in 1 s; a loaded machine may delay the caller (fewer), never add any: the k-th
  // ping comes k periods after the construction at the earliest.
  EXPECT_GT(calls.size(), 100u) << "the calls must come far more often than the pings";
  EXPECT_GE(pings, 8);
  EXPECT_LE(pings, (calls.back().after - made_before) / period);
  EXPECT_EQ(received.load(), pings) << "every ping sent, none other";
}

TEST(Notify, NoSocketMeansNoOp) {
  ::unsetenv("NOTIFY_SOCKET");
  SystemdNotifier n;
  EXPECT_FALSE(n.enabled());
  n.ready("x");  // must not fail
}

TEST(Logging, JournalUnderSystemdStderrOtherwise) {
  ::unsetenv("JOURNAL_STREAM");
  ::unsetenv("INVOCATION_ID");
  EXPECT_EQ(setupLogging(), "stderr");
  ::setenv("INVOCATION_ID", "0123456789abcdef0123456789abcdef", 1);
  EXPECT_EQ(setupLogging(), "journald");
  ::unsetenv("INVOCATION_ID");
  ::setenv("JOURNAL_STREAM", "8:12345", 1);
  EXPECT_EQ(setupLogging(), "journald");
  ::unsetenv("JOURNAL_STREAM");
  setupLogging();
}

}  // namespace
}  // namespace spancal::daemon
