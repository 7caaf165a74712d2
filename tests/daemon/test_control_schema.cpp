// The control protocol's schema (daemon/spancald/request_schema.hpp): every command refuses a
// key it does not know and a value of the wrong type or outside its choices, naming the
// command, the key and what is accepted — never ignored ({"cmd":"commit","revision":-1} used to
// commit), never a raw JSON library message. Checked on the schema itself and through a running
// Service's control socket, with the session state looked at afterwards.
#include <gtest/gtest.h>

#include <filesystem>
#include <thread>

#include <nlohmann/json.hpp>

#include "control_client.hpp"
#include "daemon/common/config.hpp"
#include "daemon/spancald/request_schema.hpp"
#include "daemon/spancald/service.hpp"
#include "daemon_fixture.hpp"

namespace spancal::daemon {
namespace {

using nlohmann::json;
using spancal::testing::ControlClient;
using spancal::testing::TempDir;
namespace fs = std::filesystem;

std::string refusal(const json& req) { return checkRequest(req).value_or("(accepted)"); }

void has(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "'" << part << "' not in: " << text;
}

TEST(ControlSchema, TheIssuesRequestsAreRefusedNamingTheKey) {
  const std::string e = refusal(json::parse(R"({"cmd":"export","format":"json","revision":-1})"));
  has(e, "export: unknown key 'revision'");
  has(e, "only cmd, format");
  const std::string c = refusal(json::parse(R"({"cmd":"commit","revision":-1})"));
  has(c, "commit: unknown key 'revision'");
  has(c, "no other key than cmd");
  has(refusal(json::parse(R"({"cmd":"start","placements":-1})")),
      "start: unknown key 'placements'");
}

TEST(ControlSchema, WrongTypesNameTheKeyAndItsTypeNeverALibraryMessage) {
  for (const char* value : {"5", "true", "null", "[\"yaml\"]", "{\"a\":1}", "1.5"}) {
    const std::string r =
        refusal(json::parse(std::string(R"({"cmd":"export","format":)") + value + "}"));
    has(r, "export: key 'format' must be a string (one of yaml, json, kalibr), got ");
    EXPECT_EQ(r.find("json.exception"), std::string::npos) << r;
  }
  has(refusal(json::parse(R"({"cmd":"export","format":"xml"})")),
      "export: format 'xml' is not accepted (one of yaml, json, kalibr)");
  has(refusal(json::parse(R"({"cmd":"nope"})")), "unknown command 'nope' (status, start, check");
  has(refusal(json::parse(R"({"cmd":5})")), "expected an object with a string \"cmd\"");
  has(refusal(json::parse(R"([1])")), "expected an object with a string \"cmd\"");
}

TEST(ControlSchema, EveryCommandRefusesAnUnknownKeyAndAcceptsItsOwn) {
  ASSERT_GE(commandSchemas().size(), 11u);
  for (const auto& s : commandSchemas()) {
    EXPECT_EQ(refusal({{"cmd", s.cmd}}), "(accepted)") << s.cmd;
    has(refusal({{"cmd", s.cmd}, {"x", 1}}), s.cmd + ": unknown key 'x'");
    for (const auto& k : s.keys) {
      for (const auto& choice : k.choices)
        EXPECT_EQ(refusal({{"cmd", s.cmd}, {k.key, choice}}), "(accepted)") << s.cmd << k.key;
      has(refusal({{"cmd", s.cmd}, {k.key, 1}}), "key '" + k.key + "' must be a string");
      EXPECT_EQ(requestString({{"cmd", s.cmd}}, k.key), k.fallback);
    }
  }
}

// A service on frames that never show the target: enough to start, refuse and answer.
class BlankFrames : public FrameSource {
 public:
  std::vector<CapturedImage> capture(const act::Capture& shot) override {
    std::vector<CapturedImage> out;
    for (const auto& c : shot.cameras) out.push_back({c, cv::Mat(), "no frame in this test"});
    return out;
  }
};
class NoTarget : public TargetDetector {
 public:
  ViewOutcome detect(const std::string& camera, const cv::Mat&) const override {
    return {camera, false, 0, "target not found: test"};
  }
};
class NoSolve : public SessionSolver {
 public:
  SolveOutcome solve(const Session&, const SessionDetections&) const override {
    SolveOutcome o;
    o.error = "not in this test";
    return o;
  }
};

struct Served {
  TempDir dir;
  DaemonConfig cfg;
  std::unique_ptr<Service> service;
  Served() {
    cfg = parseConfig(spancal::testing::validConfigText(dir), dir.path() / "spancald.toml");
    cfg.control.socket = dir.path() / "c.sock";
    cfg.output.dir = dir.path() / "out";
    cfg.sessions.dir = dir.path() / "sessions";
    ServiceParts parts;
    parts.frames = std::make_unique<BlankFrames>();
    parts.detector = std::make_unique<NoTarget>();
    parts.solver = std::make_unique<NoSolve>();
    service = std::make_unique<Service>(cfg, std::move(parts));
    service->start();
  }
  ~Served() { service->stop(); }
  json ask(const std::string& line) {
    ControlClient c(cfg.control.socket.string());
    const auto a = c.request(line, 5000);
    EXPECT_TRUE(a.has_value()) << line;
    return a ? json::parse(*a) : json();
  }
  std::size_t sessions() const {
    std::size_t n = 0;
    if (fs::exists(cfg.sessions.dir))
      for ([[maybe_unused]] const auto& e : fs::directory_iterator(cfg.sessions.dir)) ++n;
    return n;
  }
};

TEST(ControlSchema, TheServiceActsOnNoRequestWithAnUnknownKey) {
  Served s;
  const json e = s.ask(R"({"cmd":"export","format":"json","revision":-1})");
  EXPECT_EQ(e["ok"], false) << e;
  has(e.value("error", ""), "export: unknown key 'revision'");
  const json st0 = s.ask(R"({"cmd":"status"})")["status"];
  EXPECT_EQ(st0["phase"], "idle");
  const std::size_t sessions_before = s.sessions();

  const json start = s.ask(R"({"cmd":"start","placements":-1})");
  EXPECT_EQ(start["ok"], false) << start;
  has(start.value("error", ""), "start: unknown key 'placements'");
  EXPECT_EQ(s.ask(R"({"cmd":"status"})")["status"]["phase"], "idle") << "not started";
  EXPECT_EQ(s.sessions(), sessions_before) << "no session folder";

  const json commit = s.ask(R"({"cmd":"commit","revision":-1})");
  EXPECT_EQ(commit["ok"], false) << commit;
  has(commit.value("error", ""), "commit: unknown key 'revision'");
  EXPECT_FALSE(fs::exists(s.cfg.output.dir / "extrinsics.json"));

  const json typed = s.ask(R"({"cmd":"export","format":5})");
  EXPECT_EQ(typed["ok"], false);
  has(typed.value("error", ""), "export: key 'format' must be a string");
  EXPECT_EQ(typed.dump().find("json.exception"), std::string::npos) << typed;

  // The control server's own command goes through the same schema.
  ControlClient w(s.cfg.control.socket.string());
  const json watch = json::parse(w.request(R"({"cmd":"watch","since":0})").value_or("{}"));
  EXPECT_EQ(watch["ok"], false) << watch;
  has(watch.value("error", ""), "watch: unknown key 'since'");

  // The same requests without the unknown key are acted on: the refusals were the key's.
  const json started = s.ask(R"({"cmd":"start"})");
  EXPECT_EQ(started["ok"], true) << started;
  EXPECT_NE(started["status"]["phase"], "idle");
  EXPECT_EQ(s.ask(R"({"cmd":"abort"})")["ok"], true);
  const json none = s.ask(R"({"cmd":"export","format":"json"})");
  has(none.value("error", ""), "nothing committed yet");
}

}  // namespace
}  // namespace spancal::daemon
