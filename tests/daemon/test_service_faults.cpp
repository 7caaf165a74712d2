// Faults at the service's edges, each through the whole service: a camera missing when the
// service starts (real rig path on in-process fake cameras), and a control peer with the wrong
// uid. In each case the service keeps running, says why, and the committed extrinsics are
// unchanged.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "acquire/fake_camera.hpp"
#include "daemon/spancald/real_seams.hpp"
#include "daemon_fixture.hpp"
#include "service_harness.hpp"
#include "solution_fixture.hpp"

namespace spancal::daemon {
namespace {

using namespace spancal::testing;

std::string readText(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string replaceOnce(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

// The fixture's three-camera configuration, its socket in the test folder, and a calibration
// committed before the service starts (the one every fault must leave alone).
DaemonConfig faultConfig(const TempDir& dir) {
  std::string text = validConfigText(dir);
  text = replaceOnce(text, "socket = \"control.sock\"",
                     "socket = \"" + (dir.path() / "control.sock").string() + "\"");
  DaemonConfig c = parseConfig(text, dir.path() / "spancald.toml");
  CommitStore store({c.output.dir, c.output.mode, std::nullopt, 5});
  store.commit(spancal::testing::testRecord(2, "earlier-session"));
  return c;
}

std::size_t sessionFolders(const DaemonConfig& c) {
  std::size_t n = 0;
  std::error_code ec;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(c.sessions.dir, ec))
    ++n;
  return n;
}

TEST(ServiceFaults, CameraMissingAtStartIsNamedAndNoSessionStartsUntilItIsBack) {
  TempDir dir;
  DaemonConfig config = faultConfig(dir);
  const std::string committed = readText(config.output.dir / kExtrinsicsJson);
  // Three in-process fake cameras through the real rig path; cam2 does not answer.
  std::vector<std::unique_ptr<acquire::fake::FakeCameraControl>> ctl;
  acquire::RigConfig rc;
  std::vector<acquire::CameraOpener> openers;
  std::vector<std::string> names;
  for (std::size_t i = 0; i < config.cameras.size(); ++i) {
    ctl.push_back(std::make_unique<acquire::fake::FakeCameraControl>());
    ctl.back()->camera = static_cast<int>(i);
    ctl.back()->width = 320;
    ctl.back()->height = 240;
    acquire::CameraConfig cc = config.cameras[i].acquisition;
    cc.roi = acquire::Roi{0, 0, 320, 240};
    cc.expected_size.reset();  // small fakes: the intrinsics' image size is not what is tested
    rc.cameras.push_back(cc);
    openers.push_back(acquire::fake::fake_opener("S" + std::to_string(i + 1), ctl.back().get()));
    names.push_back(config.cameras[i].name);
  }
  ctl[1]->fail_opens = 1'000'000;
  ServiceParts parts;
  parts.frames = std::make_unique<RigFrameSource>(
      rc, names, std::chrono::milliseconds(2000), openers,
      RigStartRetry{std::chrono::milliseconds(50), std::chrono::milliseconds(200)});
  parts.detector = std::make_unique<MethodDetector>(config);
  parts.solver = std::make_unique<MethodSolver>();
  Running r(config, std::move(parts));
  ControlClient c(r.config.control.socket.string());
  ASSERT_TRUE(c.connected());

  // The service runs and says which camera is missing, and why.
  json s = currentStatus(c);
  ASSERT_TRUE(s["unavailable_cameras"].contains("cam2")) << s.dump();
  EXPECT_EQ(s["unavailable_cameras"].size(), 1u) << s.dump();
  EXPECT_NE(s["unavailable_cameras"]["cam2"].get<std::string>().find("not answering"),
            std::string::npos)
      << s.dump();
  // A session is refused, naming it; nothing is recorded, nothing committed.
  const json a = request(c, R"({"cmd":"start"})");
  EXPECT_EQ(a["ok"], false) << a.dump();
  EXPECT_NE(a["message"].get<std::string>().find("cam2"), std::string::npos) << a.dump();
  EXPECT_EQ(a["status"]["phase"], "idle");
  EXPECT_EQ(sessionFolders(r.config), 0u);
  EXPECT_EQ(readText(r.config.output.dir / kExtrinsicsJson), committed);
  EXPECT_EQ(request(c, R"({"cmd":"ping"})")["ok"], true);

  // The camera comes back: the source starts the rig by itself and a session can start.
  ctl[1]->fail_opens = 0;
  s = waitStatus(
      c, [](const json& j) { return j["unavailable_cameras"].empty(); }, 20);
  EXPECT_TRUE(s["unavailable_cameras"].empty()) << s.dump();
  const json b = request(c, R"({"cmd":"start"})");
  EXPECT_EQ(b["ok"], true) << b.dump();
  EXPECT_EQ(request(c, R"({"cmd":"abort"})")["ok"], true);
  EXPECT_EQ(readText(r.config.output.dir / kExtrinsicsJson), committed);
}

// A frame source that is never asked for frames (no session runs in this test).
class NoFrames : public FrameSource {
 public:
  std::vector<CapturedImage> capture(const act::Capture&) override { return {}; }
};

// What a peer gets when it connects and asks to start a session; run as `uid` (root only:
// fork, drop to uid, connect) or as this process.
std::string startAs(const std::string& socket, std::optional<uid_t> uid) {
  if (!uid) {
    ControlClient c(socket);
    if (!c.connected()) return "(cannot connect)";
    c.send("{\"cmd\":\"start\"}\n");
    const auto a = c.line();
    return a ? *a : "(no answer)";
  }
  int p[2];
  if (::pipe(p) != 0) return "(pipe failed)";
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::setgid(*uid) != 0 || ::setuid(*uid) != 0) ::_exit(3);
    ControlClient c(socket);
    std::string out = "(cannot connect)";
    if (c.connected()) {
      c.send("{\"cmd\":\"start\"}\n");
      const auto a = c.line();
      out = a ? *a : "(no answer)";
    }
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
  return got;
}

TEST(ServiceFaults, PeerWithTheWrongUidIsRefusedAndChangesNothing) {
  TempDir dir;
  DaemonConfig config = faultConfig(dir);
  const std::string committed = readText(config.output.dir / kExtrinsicsJson);
  // As root the peer is a child that drops to uid 65534 (the kernel's SO_PEERCRED path). As
  // another user the test cannot change uid, so the service is told its own uid is another
  // one (the seam) and this process is the stranger.
  std::optional<uid_t> peer_uid;
  uid_t expected = ::geteuid();
  if (::geteuid() == 0) {
    peer_uid = expected = 65534;
    ::chmod(dir.path().c_str(), 0777);  // let the child reach the socket; the uid check stops it
  } else {
    config.control.service_uid = ::geteuid() + 1;
  }
  ServiceParts parts;
  parts.frames = std::make_unique<NoFrames>();
  parts.detector = std::make_unique<MethodDetector>(config);
  parts.solver = std::make_unique<MethodSolver>();
  Running r(config, std::move(parts));
  if (peer_uid) ::chmod(r.config.control.socket.c_str(), 0666);

  const std::string got = startAs(r.config.control.socket.string(), peer_uid);
  EXPECT_NE(got.find("permission denied: uid " + std::to_string(expected)), std::string::npos)
      << got;
  EXPECT_EQ(r.service->control().counters().refused_peers, 1u);
  EXPECT_EQ(r.service->control().counters().requests, 0u) << "the stranger's start was read";
  // The service is unaffected: no session, nothing committed, still answering.
  EXPECT_EQ(sessionFolders(r.config), 0u);
  EXPECT_EQ(readText(r.config.output.dir / kExtrinsicsJson), committed);
  if (peer_uid) {
    ControlClient c(r.config.control.socket.string());
    const json s = currentStatus(c);
    EXPECT_EQ(s["phase"], "idle") << s.dump();
    EXPECT_EQ(s["committed"]["session_id"], "earlier-session") << s.dump();
  } else {
    EXPECT_EQ(r.service->request({{"cmd", "status"}})["status"]["phase"], "idle");
  }
}

}  // namespace
}  // namespace spancal::daemon
