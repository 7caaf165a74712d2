// The control socket fuzzed through the real service (docs/reliability.md, "Mutated requests
// through the service"): the Service with in-process Aravis fake cameras
// (daemon/spancald/demo_rig.hpp) and the pipe GPIO backend, driven into each session state —
// idle, collecting placements, solved and awaiting the commit, committed, checking — and in each
// one every command of the dispatcher sent as mutated lines from a fixed seed: wrong types for
// every key, 1 MiB strings, deep nesting, NaN/Infinity/1e999, negative and huge integers, unknown
// keys, binary bytes and NUL, truncated JSON, several commands on one line, empty lines and
// mutate()'s random edits. After each: every complete line got one well-formed answer; a mutated
// line is refused (every command refuses keys and values it does not know, docs/daemon.md) with
// a message (never a raw library exception text) naming the key at fault where there is one;
// `status` is still answered; the session state is unchanged; and the commit store's files are
// byte for byte what they were (they change only by the test's own commit, and then verify).
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>

#include <gtest/gtest.h>

#include "daemon/common/commit_store.hpp"
#include "daemon/spancald/demo_rig.hpp"
#include "daemon/spancald/real_seams.hpp"
#include "service_harness.hpp"
#include "support/mutate.hpp"
#include "support/temp_dir.hpp"

namespace spancal::daemon {
namespace {

using namespace spancal::testing;
using Clock = std::chrono::steady_clock;

// --- The protocol the fuzz holds the service to ---

// The dispatcher's commands (Service::answer, and the control server's "watch"). The test
// checks that the service's own list, in its answer to an unknown command, names each one.
const std::vector<std::string> kCommands = {"status", "start", "check",  "confirm",
                                            "abort",  "retry", "commit", "history",
                                            "export", "watch", "ping"};

// The keys a command accepts besides "cmd", each with the values it accepts (JSON text).
std::map<std::string, std::vector<std::string>> keysOf(const std::string& cmd) {
  if (cmd == "export") return {{"format", {"\"yaml\"", "\"json\"", "\"kalibr\""}}};
  return {};
}

std::string canonical(const std::string& cmd) {
  std::string s = "{\"cmd\":\"" + cmd + "\"";
  for (const auto& [key, values] : keysOf(cmd)) s += ",\"" + key + "\":" + values.back();
  return s + "}";
}

// A line a strict service carries out: a request object of a known command with only the keys
// it accepts, each with a value it accepts. Every other line must be refused.
bool strictlyValid(const std::string& line, std::size_t max_bytes) {
  if (line.size() > max_bytes) return false;
  std::string why;
  const auto req = parseRequestLine(line, why);
  if (!req) return false;
  const std::string cmd = (*req)["cmd"];
  if (std::find(kCommands.begin(), kCommands.end(), cmd) == kCommands.end()) return false;
  const auto keys = keysOf(cmd);
  for (const auto& [key, value] : req->items()) {
    if (key == "cmd") continue;
    const auto k = keys.find(key);
    if (k == keys.end()) return false;
    const json v = value;
    if (std::none_of(k->second.begin(), k->second.end(),
                     [&](const std::string& t) { return json::parse(t) == v; }))
      return false;
  }
  return true;
}

// The lines the server sees in `bytes` (split at '\n', one trailing '\r' dropped, as
// ControlServer::readFrom does); the empty ones get no answer, every other one gets one.
std::vector<std::string> answeredLines(const std::string& bytes) {
  std::vector<std::string> out;
  std::size_t from = 0;
  for (std::size_t nl; (nl = bytes.find('\n', from)) != std::string::npos; from = nl + 1) {
    std::string l = bytes.substr(from, nl - from);
    if (!l.empty() && l.back() == '\r') l.pop_back();
    if (!l.empty()) out.push_back(l);
  }
  return out;
}

// A line for a failure message: printable, escaped, cut.
std::string shown(const std::string& s, std::size_t max = 90) {
  std::string o;
  for (std::size_t i = 0; i < s.size() && o.size() < max; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    char b[8];
    std::snprintf(b, sizeof b, "\\x%02x", c);
    o += c >= 0x20 && c < 0x7f ? std::string(1, static_cast<char>(c)) : std::string(b);
  }
  if (o.size() >= max) o += "… (" + std::to_string(s.size()) + " bytes)";
  return o;
}

// --- The mutated lines ---

struct Probe {
  std::string bytes;  // sent in one write
  std::string kind;   // what it exercises (the summary counts failures by kind)
  std::string names;  // a key the refusal must name ("": not checked)
};

std::vector<Probe> probesFor(const std::string& cmd, std::mt19937_64& rng, std::size_t max_bytes) {
  std::vector<Probe> out;
  auto add = [&](const std::string& body, const std::string& kind, const std::string& names = {}) {
    out.push_back({body + "\n", kind, names});
  };
  const std::string head = "{\"cmd\":\"" + cmd + "\"";
  auto with = [&](const std::string& key, const std::string& value) {
    return head + ",\"" + key + "\":" + value + "}";
  };
  const std::string mib(std::size_t{1} << 20, 'x');
  // Wrong types for every key: "cmd", then the command's own keys.
  std::vector<std::string> wrong = {"1", "-1", "0", "1.5", "true", "false", "null", "[]", "{}"};
  wrong.push_back("[\"" + cmd + "\"]");
  wrong.push_back("{\"" + cmd + "\":1}");
  for (const auto& w : wrong) add("{\"cmd\":" + w + "}", "wrong type", "cmd");
  for (const auto& v : {std::string(), cmd + " ", " " + cmd, std::string(cmd.size(), 'X'),
                        cmd + "\\u0000", cmd + "\\ud800"})
    add("{\"cmd\":\"" + v + "\"}", "unknown command");
  for (const auto& [key, values] : keysOf(cmd)) {
    for (const auto& w : wrong) add(with(key, w), "wrong type", key);
    for (const auto& v : {"\"\"", "\"xml\"", "\"JSON\"", "\"json \""})
      add(with(key, v), "unknown value", key);
    add(with(key, "\"" + mib + "\""), "1 MiB string", key);
  }
  // Keys it does not know: another command's, the issue's, look-alikes.
  const std::map<std::string, std::string> unknown = {
      {"bogus", "1"},          {"CMD", "\"" + cmd + "\""}, {"source", "\"client\""},
      {"cameras", "[\"c1\"]"}, {"format", "\"json\""},     {"revision", "1"}};
  for (const auto& [key, value] : unknown)
    if (!keysOf(cmd).count(key)) add(with(key, value), "unknown key", key);
  add("{\"Cmd\":\"" + cmd + "\"}", "unknown key", "cmd");
  add(with("", "1"), "unknown key");
  add(with("cmd", "\"" + cmd + "\""), "key twice", "cmd");
  // Numbers: negative (the issue's "placements": -1, "revision": -1, also next to a valid
  // key), huge, beyond double, not JSON at all.
  add(with("placements", "-1"), "integer", "placements");
  if (!keysOf(cmd).empty())
    add(canonical(cmd).substr(0, canonical(cmd).size() - 1) + ",\"revision\":-1}", "integer",
        "revision");
  for (const auto& n :
       std::vector<std::string>{"-1", "-9223372036854775809", "18446744073709551616",
                                "9223372036854775807", "1e-999", std::string(400, '9')})
    add(with("revision", n), "integer", "revision");
  for (const auto& n : {"1e999", "-1e999"}) add(with("revision", n), "1e999", "revision");
  for (const auto& n : {"NaN", "Infinity", "-Infinity", "nan", "inf"})
    add(with("revision", n), "NaN/Infinity");
  // Sizes: 1 MiB strings (inside the line limit, so they reach the command), a 1 MiB key and
  // command name, and a line above the limit.
  add("{\"cmd\":\"" + cmd + mib + "\"}", "1 MiB string");
  add(with("note", "\"" + mib + "\""), "1 MiB string", "note");
  add(with(mib, "1"), "1 MiB string");
  add(with("note", "\"" + std::string(max_bytes + 4096, 'y') + "\""), "line over the limit");
  // Deep nesting.
  auto nest = [](std::size_t depth, bool object, bool closed) {
    std::string s;
    for (std::size_t d = 0; d < depth; ++d) s += object ? "{\"a\":" : "[";
    s += "1";
    if (closed)
      for (std::size_t d = 0; d < depth; ++d) s += object ? "}" : "]";
    return s;
  };
  add(with("note", nest(40, false, true)), "deep nesting", "note");
  add(with("note", nest(70, true, true)), "deep nesting", "note");
  add(with("note", nest(100000, false, false)), "deep nesting", "note");
  add(std::string(100000, '['), "deep nesting");
  // Binary bytes, NUL, invalid UTF-8.
  add(canonical(cmd) + std::string(1, '\0'), "binary/NUL");
  add("{\"cmd\":\"" + cmd + std::string(1, '\0') + "\"}", "binary/NUL");
  add("{\"cmd\":\"" + cmd + "\xff\xfe\"}", "binary/NUL");
  add(with("note", "\"\xc3\x28\""), "binary/NUL");
  add(with("\xff", "1"), "binary/NUL");
  std::string noise(200, '\0');
  for (auto& ch : noise) ch = static_cast<char>(rng() & 0xff);
  add(noise, "binary/NUL");
  // Truncated JSON: prefixes of the valid line.
  const std::string full = canonical(cmd);
  for (std::size_t n = 1; n < full.size(); n += std::max<std::size_t>(1, full.size() / 10))
    add(full.substr(0, n), "truncated");
  // Several commands on one line, or several lines in one write.
  add(full + full, "many per line");
  add(full + " " + canonical("status"), "many per line");
  add("[" + full + "," + full + "]", "many per line");
  add(full + ";" + full, "many per line");
  add("{\"cmd\":[" + full + "]}", "many per line", "cmd");
  add(with("bogus", "1") + "\n" + with("bogus", "2") + "\n{\"cmd\":5}", "many lines per write");
  // Empty lines (no answer) around and between lines that get one.
  add("", "empty");
  add("\r", "empty");
  add("   ", "empty");
  add("\t", "empty");
  add("\n\n" + with("bogus", "1") + "\n", "empty", "bogus");
  // Random edits of the valid line and of one with a nested value; a result a strict service
  // would carry out is drawn again (those are what the states are driven with).
  const std::vector<std::string> seeds = {full, with("bogus", "[1,{\"a\":null},\"z\"]")};
  for (int k = 0; k < 12; ++k) {
    std::string m;
    for (int tries = 0; tries < 100; ++tries) {
      m = mutate(seeds[static_cast<std::size_t>(k) % seeds.size()], rng) + "\n";
      const auto lines = answeredLines(m);
      if (std::none_of(lines.begin(), lines.end(),
                       [&](const std::string& l) { return strictlyValid(l, max_bytes); }))
        break;
    }
    out.push_back({m, "random edit", {}});
  }
  return out;
}

// --- A peer on the control socket ---

class Peer {
 public:
  explicit Peer(const std::string& path) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      ::close(fd_);
      fd_ = -1;
    }
  }
  ~Peer() {
    if (fd_ >= 0) ::close(fd_);
  }
  Peer(const Peer&) = delete;
  Peer& operator=(const Peer&) = delete;
  bool connected() const { return fd_ >= 0; }
  bool send(const std::string& bytes) {
    for (std::size_t at = 0; at < bytes.size();) {
      const ssize_t n = ::send(fd_, bytes.data() + at, bytes.size() - at, MSG_NOSIGNAL);
      if (n <= 0) return false;
      at += static_cast<std::size_t>(n);
    }
    return true;
  }
  // The next answer line, skipping broadcast events (a connection a mutated "watch" turned into
  // a subscriber gets those too); nullopt on timeout or EOF.
  std::optional<std::string> answer(int timeout_ms = 10000) {
    for (;;) {
      auto l = line(timeout_ms);
      if (!l) return l;
      try {
        const json j = json::parse(*l);
        if (j.is_object() && j.contains("event") && !j.contains("ok")) continue;
      } catch (const std::exception&) {
      }
      return l;
    }
  }

 private:
  std::optional<std::string> line(int timeout_ms) {
    for (;;) {
      const auto nl = buf_.find('\n', scanned_);
      if (nl != std::string::npos) {
        std::string l = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        scanned_ = 0;
        return l;
      }
      scanned_ = buf_.size();
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, timeout_ms) <= 0) return std::nullopt;
      char b[65536];
      const ssize_t n = ::recv(fd_, b, sizeof b, 0);
      if (n <= 0) return std::nullopt;
      buf_.append(b, static_cast<std::size_t>(n));
    }
  }
  int fd_ = -1;
  std::string buf_;
  std::size_t scanned_ = 0;
};

// --- The fixture: a session driven into each state ---

std::map<std::string, std::string> filesUnder(const std::filesystem::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::ifstream in(e.path(), std::ios::binary);
    out[e.path().string()] = {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  return out;
}

// What must not change while a state is fuzzed (the message may: refusals are said).
json signature(const json& s) {
  return {{"phase", s["phase"]},
          {"session_id", s["session_id"]},
          {"kind", s["session_kind"]},
          {"placement", s["placement"]},
          {"shot", s["shot"]},
          {"accepted_views", s["accepted_views"]},
          {"committed", s["committed"].is_object() ? s["committed"]["revision"] : json()}};
}

enum class State { Idle, Collecting, AwaitingCommit, Committed, Checking };
const char* stateName(State s) {
  const char* names[] = {"idle", "collecting placements", "solved, awaiting commit", "committed",
                         "checking"};
  return names[static_cast<int>(s)];
}

// The service's answer when its thread was busy for 5 s (Service::request): an answer, but
// not the command's.
constexpr const char* kBusy = "did not answer within";

struct Tally {
  int probes = 0, lines = 0, answers = 0, restores = 0, busy = 0;
  double seconds = 0;
  std::vector<std::string> failures;
  std::map<std::string, int> failed_kinds;
};

class ServiceFuzz : public ::testing::Test {
 protected:
  void SetUp() override {
    DemoRigOptions o;
    o.method = Method::R;
    o.cameras = 2;
    o.placements = 3;
    o.seed = 5;
    rig = std::make_unique<DemoRig>(dir.path(), o);
    config = parseConfig(
        rig->configText(dir.path(), "[gates]\nmin_views_per_camera = 3\n[check]\nplacements = 1\n"),
        dir.path() / "spancald.toml");
    config.behaviour.auto_commit = false;  // the solved session waits for `commit`
    // 1 MiB strings reach the commands; the line over the limit is refused as such.
    config.control.max_message_bytes = std::size_t{2} << 20;
    ServiceParts parts;
    std::vector<std::string> names;
    for (const auto& c : config.cameras) names.push_back(c.name);
    parts.frames = std::make_unique<RigFrameSource>(
        rig->rigConfig(config), names, std::chrono::milliseconds(5000), rig->openers());
    parts.detector = makeDetector(config);
    parts.solver = makeSolver(config);
    run = std::make_unique<Running>(config, std::move(parts));
    drive = std::make_unique<ControlClient>(config.control.socket.string());
    fuzz = std::make_unique<Peer>(config.control.socket.string());
    ASSERT_TRUE(drive->connected() && fuzz->connected());
  }

  // The status now. On a loaded machine the service may answer that its thread did not
  // answer within 5 s (a commit's or a session end's writes); that is no status: asked again.
  json status() {
    for (int k = 0; k < 20; ++k) {
      const json a = request(*drive, R"({"cmd":"status"})");
      if (a.contains("status") && a["status"].is_object()) return a["status"];
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ADD_FAILURE() << "no status in 20 answers";
    return json();
  }
  json settled() {
    return waitStatus(
        *drive, [](const json& s) { return s["phase"] != "capturing" && s["phase"] != "solving"; });
  }

  // Drives the service from idle into `s` with the operator's own lines and presses.
  void enter(State s) {
    if (s == State::Collecting || s == State::AwaitingCommit) {
      rig->showNothing();  // a mutated confirm that is carried out captures nothing usable
      ASSERT_EQ(request(*drive, R"({"cmd":"start"})")["ok"], true);
      waitStatus(*drive, [](const json& j) { return j["phase"] == "waiting-confirm"; });
    }
    if (s == State::AwaitingCommit) solveRunning();
    if (s == State::Checking) {
      rig->showNothing();
      ASSERT_EQ(request(*drive, R"({"cmd":"check"})")["ok"], true);
      waitStatus(*drive, [](const json& j) {
        return j["phase"] == "waiting-confirm" && j["session_kind"] == "check";
      });
    }
  }

  // Every shot of the running session, the target shown where the prompt puts it, then solved.
  void solveRunning() {
    runPlan(*run, *drive, [&](const json& st) {
      rig->show(st["placement"].get<int>() - 1, st["group"].get<std::string>());
    });
    const json st = waitStatus(
        *drive, [](const json& j) { return j["phase"] != "solving"; }, 120);
    rig->showNothing();
    ASSERT_EQ(st["phase"], "awaiting-commit") << st.dump();
  }

  // Back to `s` after a line changed the session (only a line carried out can): abort what
  // runs, enter again.
  void restore(State s) {
    if (status()["phase"] != "idle") {
      request(*drive, R"({"cmd":"abort"})");
      waitStatus(*drive, [](const json& j) { return j["phase"] == "idle"; });
    }
    enter(s);
  }

  void verifyCommitted(const json& st, std::vector<std::string>& failures) {
    const int revision = st["committed"]["revision"];
    for (const char* name : {kExtrinsicsJson, kExtrinsicsYaml}) {
      try {
        const CommitRecord r = verifyCommittedFile(config.output.dir / name);
        if (r.revision != revision)
          failures.push_back(std::string(name) + " is revision " + std::to_string(r.revision) +
                             ", status says " + std::to_string(revision));
      } catch (const std::exception& e) {
        failures.push_back(std::string(name) + " does not verify: " + e.what());
      }
    }
  }

  // One probe and its checks; the state restored when a line changed it.
  void send(State state, const std::string& cmd, const Probe& p, Tally& t, json& sig,
            std::map<std::string, std::string>& files) {
    auto fail = [&](const std::string& why) {
      t.failures.push_back(std::string(stateName(state)) + " / " + cmd + " / " + p.kind + ": " +
                           shown(p.bytes) + " -> " + why);
      ++t.failed_kinds[p.kind];
    };
    const std::vector<std::string> lines = answeredLines(p.bytes);
    ++t.probes;
    t.lines += static_cast<int>(lines.size());
    ASSERT_TRUE(fuzz->send(p.bytes + "{\"cmd\":\"status\"}\n"));
    bool carried_out = false;
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const auto a = fuzz->answer();
      ASSERT_TRUE(a.has_value()) << "no answer within 10 s to line " << i + 1 << " of "
                                 << shown(p.bytes) << " (" << stateName(state) << ")";
      ++t.answers;
      json j;
      try {
        j = json::parse(*a);
      } catch (const std::exception& e) {
        fail(std::string("answer is not JSON: ") + e.what());
        continue;
      }
      if (!j.is_object() || !j.contains("ok") || !j["ok"].is_boolean()) {
        fail("answer without a boolean \"ok\": " + shown(*a));
        continue;
      }
      if (j["ok"] == true) {
        carried_out = true;
        fail("carried out (ok: true); a strict service refuses it");
        continue;
      }
      const json& m = j.contains("error") ? j["error"] : j["message"];
      const std::string text = m.is_string() ? m.get<std::string>() : std::string();
      if (text.find(kBusy) != std::string::npos) {
        ++t.busy;  // not judged: the line was not answered by the command
        continue;
      }
      if (text.find_first_not_of(" \t") == std::string::npos)
        fail("refused without a message: " + shown(*a));
      else if (text.find("[json.exception") != std::string::npos)
        fail("raw library message: " + shown(text, 160));
      else if (lines.size() == 1 && !p.names.empty() && text.find(p.names) == std::string::npos)
        fail("the refusal does not name '" + p.names + "': " + shown(text, 160));
    }
    // The status after it: answered, and the state as before.
    const auto a = fuzz->answer();
    ASSERT_TRUE(a.has_value()) << "status not answered after " << shown(p.bytes);
    json st = json::parse(*a);
    if (st["ok"] != true && st.value("error", "").find(kBusy) != std::string::npos) {
      ++t.busy;
      st = {{"ok", true}, {"status", settled()}};
    }
    ASSERT_EQ(st["ok"], true) << "status after " << shown(p.bytes) << ": " << *a;
    st = st["status"];
    if (signature(st) != sig) {
      st = settled();  // a capture or solve a carried-out line started
      if (!carried_out && signature(st) != sig)
        fail("refused, yet the session changed: " + signature(st).dump());
    }
    auto now = filesUnder(config.output.dir);
    if (now != files) {
      if (st["committed"].is_object() && signature(st)["committed"] != sig["committed"]) {
        fail("committed revision " + st["committed"]["revision"].dump());
        verifyCommitted(st, t.failures);
      } else {
        fail("the commit store's files changed without a commit");
      }
      files = std::move(now);
    }
    if (signature(st) != sig) {
      ++t.restores;
      restore(state);
      sig = signature(status());
    }
  }

  Tally fuzzState(State state, std::mt19937_64& rng) {
    Tally t;
    const auto t0 = Clock::now();
    std::map<std::string, std::vector<Probe>> probes;
    std::size_t most = 0;
    for (const auto& cmd : kCommands) {
      probes[cmd] = probesFor(cmd, rng, config.control.max_message_bytes);
      most = std::max(most, probes[cmd].size());
      for (const auto& p : probes[cmd])  // the generator's own promise
        for (const auto& l : answeredLines(p.bytes))
          EXPECT_FALSE(strictlyValid(l, config.control.max_message_bytes)) << shown(l);
    }
    json sig = signature(status());
    auto files = filesUnder(config.output.dir);
    // Round robin over the commands, so each is fuzzed in every state even where the state has
    // to be restored (a session solved again is the costly one: at most 2).
    const int max_restores = state == State::AwaitingCommit ? 2 : 40;
    for (std::size_t k = 0; k < most && !HasFatalFailure(); ++k) {
      for (const auto& cmd : kCommands) {
        if (k >= probes[cmd].size()) continue;
        send(state, cmd, probes[cmd][k], t, sig, files);
        if (HasFatalFailure()) return t;
        if (t.restores > max_restores || Clock::now() - t0 > std::chrono::seconds(60)) {
          t.failures.push_back(std::string(stateName(state)) + ": stopped after " +
                               std::to_string(t.probes) + " probes (" + std::to_string(t.restores) +
                               " restores)");
          k = most;
          break;
        }
      }
    }
    // A connection that ends inside a line gets no answer; the service goes on.
    {
      Peer cut(config.control.socket.string());
      EXPECT_TRUE(cut.send("{\"cmd\":\"" + std::string(100000, 'z')));
    }
    EXPECT_EQ(signature(status()), sig) << stateName(state);
    t.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return t;
  }

  TempDir dir;
  std::unique_ptr<DemoRig> rig;
  DaemonConfig config;
  std::unique_ptr<Running> run;
  std::unique_ptr<ControlClient> drive;
  std::unique_ptr<Peer> fuzz;
};

TEST_F(ServiceFuzz, EveryCommandMutatedInEveryStateIsRefusedAndChangesNothing) {
  // The dispatcher's list of its commands names every one the fuzz sends.
  const json unknown = request(*drive, R"({"cmd":"no-such-command"})");
  ASSERT_EQ(unknown["ok"], false);
  const std::string listed = unknown.value("error", unknown.value("message", ""));
  for (const auto& cmd : kCommands)
    EXPECT_NE(listed.find(cmd), std::string::npos) << cmd << " in " << listed;

  std::mt19937_64 rng(2121);
  const auto t0 = Clock::now();
  std::vector<std::pair<State, Tally>> runs;
  for (const State s :
       {State::Idle, State::Collecting, State::AwaitingCommit, State::Committed, State::Checking}) {
    if (s == State::Collecting || s == State::Checking) enter(s);
    if (s == State::AwaitingCommit) solveRunning();  // the session collecting left running
    if (s == State::Committed) {
      ASSERT_EQ(request(*drive, R"({"cmd":"commit"})")["ok"], true);
      const json st = waitStatus(
          *drive, [](const json& j) { return j["phase"] == "idle" && j["committed"].is_object(); });
      std::vector<std::string> bad;
      verifyCommitted(st, bad);
      ASSERT_TRUE(bad.empty()) << bad.front();
    }
    ASSERT_FALSE(HasFatalFailure());
    runs.emplace_back(s, fuzzState(s, rng));
    ASSERT_FALSE(HasFatalFailure()) << stateName(s);
  }
  // After it all: the check aborted, status answered, the committed files verify.
  EXPECT_EQ(request(*drive, R"({"cmd":"abort"})")["ok"], true);
  const json st = waitStatus(*drive, [](const json& j) { return j["phase"] == "idle"; });
  ASSERT_TRUE(st["committed"].is_object()) << st.dump();
  std::vector<std::string> bad;
  verifyCommitted(st, bad);
  EXPECT_TRUE(bad.empty()) << bad.front();

  int probes = 0, lines = 0, answers = 0, failures = 0;
  for (const auto& [s, t] : runs) {
    std::printf(
        "%-24s %5d probes, %5d lines answered of %5d, %4zu failures, %d restores, %d busy, %.1f "
        "s\n",
        stateName(s), t.probes, t.answers, t.lines, t.failures.size(), t.restores, t.busy,
        t.seconds);
    for (const auto& [kind, n] : t.failed_kinds)
      std::printf("    %4d failed: %s\n", n, kind.c_str());
    probes += t.probes, lines += t.lines, answers += t.answers;
    failures += static_cast<int>(t.failures.size());
    std::string first;
    for (std::size_t i = 0; i < t.failures.size() && i < 25; ++i) first += t.failures[i] + "\n";
    EXPECT_TRUE(t.failures.empty())
        << t.failures.size() << " failures in state " << stateName(s) << "; the first:\n"
        << first;
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("total: %d probes, %d lines, %d answers, %d failures, %.1f s\n", probes, lines,
              answers, failures, seconds);
  EXPECT_EQ(answers, lines) << "every complete line answered once";
}

}  // namespace
}  // namespace spancal::daemon
