// The control server bounded and unbreakable (docs/reliability.md): invalid UTF-8 and other
// hostile bytes answered with an error (never a crash), answers with invalid UTF-8 replaced,
// duplicate keys refused, a connection limit that closes the longest idle connection to make
// room, an idle timeout counted from the last complete line that spares watchers, watchers
// capped, supplementary groups in the peer rule, one flooding peer not starving the rest, and
// 1200 mutated request lines through a live server.
#include <grp.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <random>
#include <thread>

#include <nlohmann/json.hpp>

#include "control_client.hpp"
#include "daemon/spancald/control_server.hpp"
#include "support/cannot_run.hpp"
#include "support/mutate.hpp"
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
  explicit Server(const std::function<void(ControlConfig&)>& tune = {}) {
    cfg.socket = dir.path() / "control.sock";
    cfg.max_message_bytes = 4096;
    if (tune) tune(cfg);
    server = std::make_unique<ControlServer>(cfg, [](const json& req, const PeerCredentials& p) {
      if (req["cmd"] == "echo")
        return json{{"ok", true}, {"echo", req.value("text", "")}, {"uid", p.uid}};
      if (req["cmd"] == "bytes") return json{{"ok", true}, {"echo", std::string("a\xff\xfe z")}};
      if (req["cmd"] == "throw") throw std::runtime_error("handler failed \xff on purpose");
      return json{{"ok", false}, {"error", "unknown command"}};
    });
  }
  std::string path() const { return cfg.socket.string(); }
};

json parse(const std::optional<std::string>& s) {
  EXPECT_TRUE(s.has_value()) << "no answer";
  if (!s) return json();
  try {
    return json::parse(*s);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "answer is not valid JSON: " << e.what();
    return json();
  }
}

TEST(ControlLimits, InvalidUtf8IsAnErrorReplyNeverACrash) {
  Server s;
  ControlClient c(s.path());
  for (const std::string& bad :
       {std::string("{\"cmd\":\"status\xff\"}"), std::string("\xff"),
        std::string("{\"cmd\":\"echo\",\"text\":\"ab\xff\xfe\"}"), std::string("{\"\xff\":1}"),
        std::string("{\"cmd\":\"echo\",\"text\":\"\\udc00\"}"), std::string("\xc3\x28"),
        std::string("{\"cmd\":\"echo\"}\xff")}) {
    const json a = parse(c.request(bad));
    EXPECT_EQ(a["ok"], false) << bad;
    EXPECT_NE(a["error"].get<std::string>().find("malformed"), std::string::npos) << a;
  }
  // Answers that carry invalid UTF-8 (from a handler or an exception) are sent, replaced.
  EXPECT_EQ(parse(c.request(R"({"cmd":"bytes"})"))["echo"], "a\xEF\xBF\xBD\xEF\xBF\xBD z");
  EXPECT_NE(parse(c.request(R"({"cmd":"throw"})"))["error"].get<std::string>().find("on purpose"),
            std::string::npos);
  EXPECT_EQ(parse(c.request(R"({"cmd":"echo","text":"alive"})"))["echo"], "alive");
  // Watchers get broadcast events with invalid UTF-8 replaced too.
  ControlClient w(s.path());
  EXPECT_EQ(parse(w.request(R"({"cmd":"watch"})"))["watching"], true);
  s.server->broadcast({{"event", "say"}, {"text", "x\xff"}});
  EXPECT_EQ(parse(w.line())["text"], "x\xEF\xBF\xBD");
}

TEST(ControlLimits, DuplicateKeysAndDeepNestingAreRefused) {
  Server s;
  ControlClient c(s.path());
  const json a = parse(c.request(R"({"cmd":"echo","cmd":"throw"})"));
  EXPECT_NE(a["error"].get<std::string>().find("cmd: key given twice"), std::string::npos) << a;
  const json b = parse(c.request(std::string(1000, '[') + std::string(1000, ']')));
  EXPECT_NE(b["error"].get<std::string>().find("nested deeper"), std::string::npos) << b;
}

// All slots taken: a new connection is answered, and the connection whose last request is
// oldest is told why and closed to make room (it used to be the new one that was refused).
TEST(ControlLimits, ConnectionLimitClosesTheLongestIdleToMakeRoom) {
  Server s([](ControlConfig& c) { c.max_connections = 4; });
  std::vector<std::unique_ptr<ControlClient>> held;
  for (int i = 0; i < 4; ++i) {
    held.push_back(std::make_unique<ControlClient>(s.path()));
    EXPECT_EQ(parse(held.back()->request(R"({"cmd":"echo","text":"in"})"))["echo"], "in");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // held[0] asked first, but held[1] is the one idle longest once held[0] asks again.
  EXPECT_EQ(parse(held[0]->request(R"({"cmd":"echo","text":"again"})"))["echo"], "again");
  ControlClient fifth(s.path());
  EXPECT_EQ(parse(fifth.request(R"({"cmd":"echo","text":"new"})"))["echo"], "new");
  const json closed = parse(held[1]->line());
  EXPECT_NE(closed["error"].get<std::string>().find("too many connections (4 open"),
            std::string::npos)
      << closed;
  EXPECT_NE(closed["error"].get<std::string>().find("closed to make room"), std::string::npos);
  EXPECT_FALSE(held[1]->line(500).has_value()) << "closed after being told";
  for (int i : {0, 2, 3})
    EXPECT_EQ(
        parse(held[static_cast<std::size_t>(i)]->request(R"({"cmd":"echo","text":"x"})"))["echo"],
        "x")
        << i;
  EXPECT_EQ(s.server->counters().evicted, 1u);
}

// Idleness counts from the last complete line: a byte every 300 ms without a newline does not
// keep a connection past idle_timeout; complete requests at the same pace do.
TEST(ControlLimits, TricklingBytesDoNotKeepAConnection) {
  Server s([](ControlConfig& c) { c.idle_timeout = std::chrono::seconds(1); });
  ControlClient trickle(s.path()), busy(s.path());
  std::optional<std::string> told;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 12 && !told; ++i) {
    trickle.send(i == 0 ? "{" : " ");
    EXPECT_EQ(parse(busy.request(R"({"cmd":"echo","text":"b"})"))["echo"], "b") << i;
    told = trickle.line(300);
  }
  ASSERT_TRUE(told.has_value()) << "the trickling connection was never closed";
  EXPECT_NE(json::parse(*told)["error"].get<std::string>().find("idle for 1 s"), std::string::npos)
      << *told;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(3500));
  EXPECT_EQ(parse(busy.request(R"({"cmd":"echo","text":"still"})"))["echo"], "still");
}

// Watchers are capped below max_connections: one more "watch" is refused (and stays a plain
// connection, which can be closed to make room), so a request always finds a slot.
TEST(ControlLimits, WatchersAreCappedAndLeaveASlotForRequests) {
  Server s([](ControlConfig& c) { c.max_connections = 4; });  // max_watchers 16: capped at 3
  std::vector<std::unique_ptr<ControlClient>> w;
  for (int i = 0; i < 4; ++i) {
    w.push_back(std::make_unique<ControlClient>(s.path()));
    const json a = parse(w.back()->request(R"({"cmd":"watch"})"));
    if (i < 3) {
      EXPECT_EQ(a["watching"], true) << i;
    } else {
      EXPECT_NE(a["error"].get<std::string>().find(
                    "too many watchers (3 watching, limit [control] max_watchers = 3)"),
                std::string::npos)
          << a;
    }
  }
  ControlClient op(s.path());
  const json answered = parse(op.request(R"({"cmd":"echo","text":"answered"})"));
  EXPECT_EQ(answered["echo"], "answered") << answered;
  s.server->broadcast({{"event", "still"}});
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(parse(w[static_cast<std::size_t>(i)]->line())["event"], "still");
  EXPECT_EQ(s.server->counters().refused_watchers, 1u);
}

TEST(ControlLimits, IdleConnectionsAreClosedWatchersAreNot) {
  Server s([](ControlConfig& c) { c.idle_timeout = std::chrono::seconds(1); });
  ControlClient idle(s.path());
  ControlClient watcher(s.path());
  EXPECT_EQ(parse(watcher.request(R"({"cmd":"watch"})"))["watching"], true);
  const auto t0 = std::chrono::steady_clock::now();
  const json a = parse(idle.line(4000));
  EXPECT_NE(a["error"].get<std::string>().find("idle for 1 s"), std::string::npos) << a;
  EXPECT_FALSE(idle.line(500).has_value());
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(3500));
  s.server->broadcast({{"event", "still"}});
  EXPECT_EQ(parse(watcher.line())["event"], "still");
  EXPECT_EQ(s.server->counters().idle_closed, 1u);
}

TEST(ControlLimits, OneFloodingPeerDoesNotStarveTheOthers) {
  Server s;
  ControlClient flood(s.path());
  std::atomic<bool> stop{false};
  std::thread t([&] {
    const std::string junk(65536, 'x');
    while (!stop) flood.send(junk);  // one endless line: skipped, answered once
  });
  ControlClient other(s.path());
  for (int i = 0; i < 20; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(parse(other.request(R"({"cmd":"echo","text":"x"})", 2000))["echo"], "x");
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(1000));
  }
  stop = true;
  t.join();
}

TEST(ControlLimits, PeerRuleHonoursSupplementaryGroups) {
  ControlConfig cfg;
  cfg.allowed_gids = {2000};
  EXPECT_TRUE(peerAllowed({1, 1500, 5, {7, 2000}}, cfg, 999));
  EXPECT_FALSE(peerAllowed({1, 1500, 5, {7, 8}}, cfg, 999));
  // The process's own groups come through SO_PEERGROUPS.
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
  std::vector<gid_t> mine(static_cast<std::size_t>(::getgroups(0, nullptr)));
  ::getgroups(static_cast<int>(mine.size()), mine.data());
  const auto got = peerGroups(sv[0], ::getuid(), ::getgid());
  for (gid_t g : mine) EXPECT_NE(std::find(got.begin(), got.end(), g), got.end()) << g;
  ::close(sv[0]);
  ::close(sv[1]);
}

TEST(ControlLimits, PeerInAnAllowedSupplementaryGroupIsLetIn) {
  if (::geteuid() != 0)
    SPANCAL_CANNOT_RUN("needs root: it connects as uid 65534 (setuid, setgroups)");
  Server s([](ControlConfig& c) { c.allowed_gids = {4242}; });
  ::chmod(s.dir.path().c_str(), 0777);
  ::chmod(s.path().c_str(), 0666);
  auto connectAs = [&](bool with_group) {
    int p[2];
    EXPECT_EQ(::pipe(p), 0);
    const pid_t pid = ::fork();
    if (pid == 0) {
      // Primary group nobody; 4242 only as a supplementary group (as `usermod -aG` gives).
      const gid_t extra = 4242;
      if (::setgroups(with_group ? 1 : 0, &extra) != 0 || ::setgid(65534) != 0 ||
          ::setuid(65534) != 0)
        ::_exit(3);
      ControlClient c(s.path());
      // A refusal comes unasked (and the socket closes, so a request could fail to send).
      auto a = c.connected() ? c.line(300) : std::optional<std::string>();
      if (c.connected() && !a) a = c.request(R"({"cmd":"echo","text":"member"})");
      const std::string out = a ? *a : std::string("(no answer)");
      [[maybe_unused]] auto n = ::write(p[1], out.data(), out.size());
      ::_exit(0);
    }
    ::close(p[1]);
    std::string got;
    char b[512];
    for (ssize_t n; (n = ::read(p[0], b, sizeof b)) > 0;)
      got.append(b, static_cast<std::size_t>(n));
    ::close(p[0]);
    int status = 0;
    ::waitpid(pid, &status, 0);
    return got;
  };
  EXPECT_NE(connectAs(true).find("\"echo\":\"member\""), std::string::npos);
  EXPECT_NE(connectAs(false).find("permission denied: uid 65534"), std::string::npos);
}

// Fuzz: mutated request lines through a live server. Every line that comes back is valid
// JSON, each mutation is answered before a sync request is (no hang), the server writes no
// file, and it answers normally afterwards.
TEST(ControlLimits, MutatedRequestLinesFuzz) {
  Server s;
  const std::vector<std::string> seeds = {
      R"({"cmd":"echo","text":"hello"})", R"({"cmd":"status"})",
      R"({"cmd":"export","format":"kalibr"})", R"({"cmd":"watch"})",
      R"({"cmd":"confirm","source":"client","n":[1,2,{"a":null}]})"};
  std::mt19937_64 rng(1215);
  const int n = 1200;
  int answers = 0, errors = 0;
  // Several connections: a mutation that turns into "watch" changes only its own.
  auto c = std::make_unique<ControlClient>(s.path());
  std::string parser_error;
  for (int i = 0; i < n; ++i) {
    const std::string line =
        spancal::testing::mutate(seeds[static_cast<std::size_t>(i) % seeds.size()], rng);
    // The pure parser: never throws, an error always has text.
    std::string why;
    const auto req = parseRequestLine(line, why);
    if (!req && why.empty()) parser_error = "empty error for mutation " + std::to_string(i);
    // Through the server, then a sync request that must come back (answers stay in order).
    const std::string sync = "sync" + std::to_string(i);
    ASSERT_TRUE(c->send(line + "\n{\"cmd\":\"echo\",\"text\":\"" + sync + "\"}\n")) << i;
    bool synced = false;
    const auto t0 = std::chrono::steady_clock::now();
    while (!synced) {
      const auto l = c->line(10000);
      ASSERT_TRUE(l.has_value()) << "no answer within 10 s to mutation " << i;
      const json a = parse(l);
      ++answers;
      if (a.value("ok", true) == false) ++errors;
      synced = a.value("echo", "") == sync;
    }
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(10));
    if (req && (*req)["cmd"] == "watch") c = std::make_unique<ControlClient>(s.path());
  }
  EXPECT_EQ(parser_error, "");
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(s.dir.path())) ++files;
  EXPECT_EQ(files, 1u) << "only the socket";
  ControlClient fresh(s.path());
  EXPECT_EQ(parse(fresh.request(R"({"cmd":"echo","text":"end"})"))["echo"], "end");
  std::printf("%d mutated lines: %d answers, %d errors; server up\n", n, answers, errors);
}

}  // namespace
}  // namespace spancal::daemon
