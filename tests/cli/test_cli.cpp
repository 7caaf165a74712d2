// The spancal tool as a user runs it: exit codes, messages, and that a failed solve writes
// no extrinsics file.
#include <gtest/gtest.h>

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "calib/io/extrinsics_file.hpp"
#include "calib/io/intrinsics_file.hpp"
#include "calib/io/json_file.hpp"
#include "calib/io/session.hpp"
#include "calib/render/render.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/sim/rod_session.hpp"
#include "cli_run.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

using testing::CliRun;
CliRun run(const std::string& args) { return testing::runCli(args); }

class Cli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    const CliRun r =
        run("simulate rod --out " + (dir_->path() / "good").string() + " --placements 2 --seed 4");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  // A fresh copy of the good session to break.
  std::filesystem::path copy(const std::string& name) {
    const auto to = dir_->path() / name;
    std::filesystem::copy(dir_->path() / "good", to, std::filesystem::copy_options::recursive);
    return to;
  }
  static bool wroteExtrinsics(const std::filesystem::path& d) {
    return std::filesystem::exists(d / kExtrinsicsJson) ||
           std::filesystem::exists(d / kExtrinsicsYaml);
  }
  static testing::TempDir* dir_;
};
testing::TempDir* Cli::dir_ = nullptr;

TEST_F(Cli, SolvesAndComparesASimulatedSession) {
  const auto d = copy("ok");
  const CliRun solve = run("solve " + d.string());
  ASSERT_EQ(solve.exit_code, 0) << solve.output;
  EXPECT_NE(solve.output.find("Reverse calculation (Wu et al. 2018"), std::string::npos);
  EXPECT_TRUE(wroteExtrinsics(d));
  const CliRun cmp = run("compare " + d.string() + " --max-translation-mm 0.1");
  EXPECT_EQ(cmp.exit_code, 0) << cmp.output;
}

TEST_F(Cli, MissingSessionDirectory) {
  const CliRun r = run("solve /nonexistent/session");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("/nonexistent/session"), std::string::npos) << r.output;
}

TEST_F(Cli, MissingImageNamesFileAndCameraAndWritesNothing) {
  const auto d = copy("missing-image");
  std::filesystem::remove(d / "images/p001_cam2.png");
  const CliRun r = run("solve " + d.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("p001_cam2.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cam2"), std::string::npos) << r.output;
  EXPECT_FALSE(wroteExtrinsics(d));
}

TEST_F(Cli, WrongImageSize) {
  const auto d = copy("wrong-size");
  cv::imwrite((d / "images/p000_cam1.png").string(), cv::Mat(480, 640, CV_8U, cv::Scalar(0)));
  const CliRun r = run("solve " + d.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("640x480"), std::string::npos) << r.output;
  EXPECT_FALSE(wroteExtrinsics(d));
}

TEST_F(Cli, UnreadableIntrinsicsYaml) {
  const auto d = copy("bad-yaml");
  std::ofstream(d / "cameras/cam2.yaml") << "%YAML:1.0\n---\ncamera_matrix: [[[\n";
  const CliRun r = run("solve " + d.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("cam2.yaml"), std::string::npos) << r.output;
  EXPECT_FALSE(wroteExtrinsics(d));
}

TEST_F(Cli, CameraThatSeesNoTarget) {
  const auto d = copy("no-target");
  for (const char* f : {"images/p000_cam2.png", "images/p001_cam2.png"})
    cv::imwrite((d / f).string(), cv::Mat(1026, 1282, CV_8U, cv::Scalar(60)));
  const CliRun r = run("solve " + d.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("camera 'cam2'"), std::string::npos) << r.output;
  EXPECT_FALSE(wroteExtrinsics(d));
}

TEST_F(Cli, DegenerateDataIsRefused) {
  // The same image for both placements of the base camera but the rod moved for cam2: the data
  // cannot be explained by one rig, the residual gate refuses it.
  const auto d = copy("inconsistent");
  std::filesystem::copy_file(d / "images/p000_cam1.png", d / "images/p001_cam1.png",
                             std::filesystem::copy_options::overwrite_existing);
  const CliRun r = run("solve " + d.string() + " --max-rms-px 0.5 --no-leave-one-out");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("nothing written"), std::string::npos) << r.output;
  EXPECT_FALSE(wroteExtrinsics(d));
}

TEST_F(Cli, MethodLSimulateSolveCompare) {
  const auto d = dir_->path() / "line";
  const CliRun sim = run("simulate line --out " + d.string() + " --placements 6 --seed 3");
  ASSERT_EQ(sim.exit_code, 0) << sim.output;
  const CliRun solve = run("solve " + d.string());
  ASSERT_EQ(solve.exit_code, 0) << solve.output;
  EXPECT_NE(solve.output.find("bundle adjustment"), std::string::npos) << solve.output;
  EXPECT_TRUE(wroteExtrinsics(d));
  const CliRun cmp = run("compare " + d.string() + " --max-translation-mm 0.2");
  EXPECT_EQ(cmp.exit_code, 0) << cmp.output;
}

// Method L with stated tolerances: the summary shows the refined inputs and the error budget
// per camera as method R's does (the rod part 0, the target part the bar's scale).
TEST_F(Cli, MethodLSummaryPrintsTheRefinedInputsAndTheErrorBudget) {
  const auto d = dir_->path() / "line-tolerances";
  ASSERT_EQ(run("simulate line --out " + d.string() + " --placements 6 --seed 3").exit_code, 0);
  nlohmann::json j = readJsonFile(d / kSessionFile);
  j["tolerances"] = {{"intrinsics_sigma", {{"fx", 1.0}, {"fy", 1.0}, {"cx", 1.0}, {"cy", 1.0}}},
                     {"bar_scale_sigma", 1e-4}};
  std::ofstream(d / kSessionFile) << j.dump(2);
  const CliRun solve = run("solve " + d.string() + " --no-leave-one-out");
  ASSERT_EQ(solve.exit_code, 0) << solve.output;
  for (const char* want :
       {"refined inputs (shift in units of their prior 1σ", "scale of the bar 1.0",
        "error budget (1σ, mm / arcsec): noise, intrinsics, "
        "rod, target = total",
        "model-fit gate: pass"})
    EXPECT_NE(solve.output.find(want), std::string::npos) << want << " in\n" << solve.output;
  // cam2's line: five parts, the rod's 0, the bar's and the intrinsics' not.
  const std::regex line(
      R"(\n  cam2 +([0-9.]+)/([0-9.]+) +([0-9.]+)/([0-9.]+) +([0-9.]+)/([0-9.]+) +([0-9.]+)/([0-9.]+) = ([0-9.]+)/([0-9.]+)\n)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(solve.output, m, line)) << solve.output;
  EXPECT_GT(std::stod(m[1]), 0);  // noise, mm
  EXPECT_GT(std::stod(m[3]), 0);  // intrinsics, mm
  EXPECT_EQ(std::stod(m[5]), 0);  // rod: method L has none
  EXPECT_GT(std::stod(m[7]), 0);  // bar scale, mm
  EXPECT_GE(std::stod(m[9]), std::stod(m[3]));
}

TEST_F(Cli, MethodLWithOnePlacementIsRefusedAndWritesNothing) {
  const auto d = dir_->path() / "line1";
  ASSERT_EQ(run("simulate line --out " + d.string() + " --placements 2 --seed 5").exit_code, 0);
  // Drop the second placement: one bar position cannot determine the essential matrix.
  nlohmann::json j = nlohmann::json::parse(std::ifstream(d / "session.json"));
  j["placements"].erase(1);
  std::ofstream(d / "session.json") << j.dump(2);
  const CliRun r = run("solve " + d.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("placement"), std::string::npos) << r.output;
  EXPECT_FALSE(wroteExtrinsics(d));
}

// A stand-in for spancald's control socket: answers each request line with `answer(request)`
// (a JSON array: one line per element).
class FakeControlSocket {
 public:
  FakeControlSocket(std::filesystem::path path,
                    std::function<nlohmann::json(const nlohmann::json&)> answer)
      : path_(std::move(path)) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path_.c_str(), sizeof addr.sun_path - 1);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd_, 4) != 0)
      throw std::runtime_error("fake control socket: bind/listen failed");
    thread_ = std::thread([this, answer] {
      for (;;) {
        const int c = ::accept(fd_, nullptr, nullptr);
        if (c < 0) return;
        std::string line;
        char ch = 0;
        while (::read(c, &ch, 1) == 1 && ch != '\n') line += ch;
        if (line == "quit") {
          ::close(c);
          return;
        }
        requests_.push_back(line);
        // An array answers with several lines (a watch: the reply, then events).
        const nlohmann::json a = answer(nlohmann::json::parse(line));
        std::string reply;
        for (const auto& l : a.is_array() ? a : nlohmann::json::array({a}))
          reply += l.dump() + "\n";
        if (::write(c, reply.data(), reply.size()) < 0) return;
        ::close(c);
      }
    });
  }
  ~FakeControlSocket() {
    // Wake the accept loop with a last connection that tells it to stop.
    const int c = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path_.c_str(), sizeof addr.sun_path - 1);
    if (::connect(c, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0 &&
        ::write(c, "quit\n", 5) > 0) {
    }
    ::close(c);
    thread_.join();
    ::close(fd_);
  }
  const std::vector<std::string>& requests() const { return requests_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::thread thread_;
  std::vector<std::string> requests_;
};

TEST_F(Cli, ClientSpeaksJsonLinesAndReportsRefusals) {
  const auto sock = dir_->path() / "control.sock";
  {
    FakeControlSocket server(sock, [](const nlohmann::json& req) -> nlohmann::json {
      const std::string cmd = req.at("cmd");
      if (cmd == "start")
        return {{"ok", true},
                {"message", "session started"},
                {"status",
                 {{"phase", "waiting-confirm"},
                  {"placement", 1},
                  {"placements", 3},
                  {"prompt", "seat the target on group A"}}}};
      if (cmd == "export")
        return {{"ok", true}, {"content", "format: " + req.at("format").get<std::string>() + "\n"}};
      return {{"ok", false}, {"error", "confirm before start"}};
    });
    const CliRun start = run("start --socket " + sock.string());
    EXPECT_EQ(start.exit_code, 0) << start.output;
    EXPECT_NE(start.output.find("placement 1 of 3"), std::string::npos) << start.output;
    EXPECT_NE(start.output.find("seat the target on group A"), std::string::npos) << start.output;
    const CliRun confirm = run("confirm --socket " + sock.string());
    EXPECT_EQ(confirm.exit_code, 1);
    EXPECT_NE(confirm.output.find("confirm before start"), std::string::npos) << confirm.output;
    const CliRun exp = run("export --format kalibr --socket " + sock.string());
    EXPECT_EQ(exp.exit_code, 0);
    EXPECT_NE(exp.output.find("format: kalibr"), std::string::npos) << exp.output;
    ASSERT_EQ(server.requests().size(), 3u);
    EXPECT_EQ(nlohmann::json::parse(server.requests()[0]), nlohmann::json({{"cmd", "start"}}));
  }
  const CliRun gone = run("status --socket " + sock.string());
  EXPECT_EQ(gone.exit_code, 1);
  EXPECT_NE(gone.output.find("cannot connect"), std::string::npos) << gone.output;
}

// `spancal status` during a session: the next instruction, the last placement's verdict with
// its reasons, and the coverage hints of the service's guidance.
TEST_F(Cli, StatusPrintsTheGuidance) {
  const auto sock = dir_->path() / "control.sock";
  FakeControlSocket server(sock, [](const nlohmann::json&) -> nlohmann::json {
    const nlohmann::json guidance{
        {"last",
         {{"placement", 2},
          {"shot", 1},
          {"accepted", false},
          {"reasons", {"too close to placement 1 (the points moved 0 px)"}},
          {"warnings", nlohmann::json::array()}}},
        {"coverage_complete", false},
        {"coverage_hints", {"camera cam2: no point yet in the top left of the image"}}};
    return {{"ok", true},
            {"status",
             {{"phase", "waiting-confirm"},
              {"placement", 2},
              {"placements", 3},
              {"prompt", "Set the rod to attitude 2 of 3"},
              {"group", "A"},
              {"expected_cameras", {"cam1"}},
              {"guidance", guidance}}}};
  });
  const CliRun s = run("status --socket " + sock.string());
  EXPECT_EQ(s.exit_code, 0) << s.output;
  EXPECT_NE(s.output.find("next: Set the rod to attitude 2 of 3 (group A), seen by cam1"),
            std::string::npos)
      << s.output;
  EXPECT_NE(
      s.output.find("last placement 2 shot 1: rejected: too close to placement 1 (the points"),
      std::string::npos)
      << s.output;
  EXPECT_NE(s.output.find("coverage: camera cam2: no point yet in the top left of the image"),
            std::string::npos)
      << s.output;
}

// watch: one line per event, each instruction once (in its "say" event: the shot event's
// message repeats it and is not printed), the hints a later shot can follow, the lamp.
TEST_F(Cli, WatchPrintsOneLinePerEventWithTheInstructionOnceUntilTheSessionEnds) {
  const auto sock = dir_->path() / "control.sock";
  const std::string prompt = "placement 2 of 3: Set the rod to attitude 2 of 3";
  FakeControlSocket server(sock, [&](const nlohmann::json& req) -> nlohmann::json {
    EXPECT_EQ(req.at("cmd"), "watch");
    const nlohmann::json views{{{"camera", "cam1"}, {"found", true}, {"points", 49}}};
    const nlohmann::json rejected{
        {"event", "shot"},
        {"accepted", false},
        {"lamp", "bad"},
        {"message", "placement 2 rejected: too close to placement 1"},
        {"views", views},
        {"guidance",
         {{"coverage_complete", false},
          {"coverage_hints", {"camera cam1: no point yet in the bottom right of the image"}}}}};
    const nlohmann::json accepted{{"event", "shot"},
                                  {"accepted", true},
                                  {"lamp", "ready"},
                                  {"views", views},
                                  {"message", "placement 1 accepted. Next: " + prompt}};
    return nlohmann::json::array(
        {{{"ok", true}},
         {{"event", "say"}, {"level", "info"}, {"text", "placement 1 accepted (circles: cam1 49)"}},
         {{"event", "say"}, {"level", "info"}, {"text", prompt}},
         accepted,
         {{"event", "capture"}, {"placement", 2}, {"shot", 1}, {"lamp", "busy"}},
         {{"event", "say"},
          {"level", "warn"},
          {"text", "placement 2 rejected: too close to placement 1"}},
         rejected,
         {{"event", "ended"}, {"session_id", "s1"}, {"outcome", "committed"}, {"lamp", "good"}},
         {{"event", "never printed"}}});
  });
  const CliRun w = run("watch --socket " + sock.string());
  EXPECT_EQ(w.exit_code, 0) << w.output;
  for (const char* want :
       {"WARNING: placement 2 rejected: too close to placement 1",
        "  REJECTED: cam1 49 points; hint: camera cam1: no point yet in the bottom right of the "
        "image [lamp bad]",
        "  seen: cam1 49 points [lamp ready]", "capturing placement 2 shot 1 [lamp busy]",
        "session s1 ended: committed [lamp good]"})
    EXPECT_NE(w.output.find(want), std::string::npos) << want << "\n" << w.output;
  int lines = 0;
  std::istringstream in(w.output);
  for (std::string l; std::getline(in, l);) ++lines;
  EXPECT_EQ(lines, 7) << "one line per event:\n" << w.output;
  const auto first = w.output.find("Set the rod to attitude 2 of 3");
  ASSERT_NE(first, std::string::npos) << w.output;
  EXPECT_EQ(w.output.find("Set the rod to attitude 2 of 3", first + 1), std::string::npos)
      << "the instruction twice:\n"
      << w.output;
  EXPECT_EQ(w.output.find("never printed"), std::string::npos) << "stops at the end of the session";
}

// While no event comes, watch prints the service's state every --heartbeat seconds.
TEST_F(Cli, WatchPrintsAHeartbeatWhileIdle) {
  const auto sock = dir_->path() / "control-idle.sock";
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, sock.c_str(), sizeof addr.sun_path - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(fd, 4), 0);
  // The watch connection stays open and silent for 2.6 s, then the session ends; every status
  // request (the heartbeat's own connection) is answered "idle".
  std::thread server([fd] {
    int watch = -1;
    auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);  // until it watches
    for (;;) {
      pollfd p{fd, POLLIN, 0};
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                            end - std::chrono::steady_clock::now())
                            .count();
      if (left <= 0) break;
      if (::poll(&p, 1, static_cast<int>(left)) <= 0) continue;
      const int c = ::accept(fd, nullptr, nullptr);
      std::string line;
      char ch = 0;
      while (::read(c, &ch, 1) == 1 && ch != '\n') line += ch;
      const std::string cmd = nlohmann::json::parse(line).value("cmd", "");
      const std::string reply = cmd == "watch"
                                    ? R"({"ok":true,"watching":true})"
                                      "\n"
                                    : R"({"ok":true,"status":{"phase":"idle","lamp":"good"}})"
                                      "\n";
      if (::write(c, reply.data(), reply.size()) < 0) break;
      if (cmd == "watch") {
        watch = c;
        end = std::chrono::steady_clock::now() + std::chrono::milliseconds(2600);
      } else
        ::close(c);
    }
    const std::string ended = R"({"event":"ended","session_id":"s","outcome":"aborted"})"
                              "\n";
    if (watch >= 0 && ::write(watch, ended.data(), ended.size()) > 0) ::close(watch);
  });
  const CliRun w = run("watch --heartbeat 1 --socket " + sock.string());
  server.join();
  ::close(fd);
  EXPECT_EQ(w.exit_code, 0) << w.output;
  EXPECT_NE(w.output.find("... idle, waiting for a start [lamp good] (no event for 1 s)"),
            std::string::npos)
      << w.output;
  EXPECT_NE(w.output.find("(no event for 2 s)"), std::string::npos) << w.output;
  EXPECT_NE(w.output.find("session s ended: aborted"), std::string::npos) << w.output;
}

// What the service sends is shown: unavailable cameras with the reason, the committed
// revision (the service's `committed` object), the session's progress.
TEST_F(Cli, StatusShowsUnavailableCamerasCommittedRevisionAndProgress) {
  const auto sock = dir_->path() / "control-status.sock";
  FakeControlSocket server(sock, [](const nlohmann::json&) -> nlohmann::json {
    return {{"ok", true},
            {"status",
             {{"phase", "waiting-confirm"},
              {"session_id", "20261215-050102"},
              {"placement", 2},
              {"placements", 6},
              {"shot", 2},
              {"shots", 2},
              {"group", "B"},
              {"prompt", "seat the target on group B"},
              {"accepted_views", {{"cam1", 2}, {"cam2", 1}}},
              {"last_views",
               {{{"camera", "cam2"}, {"found", true}, {"points", 49}, {"reason", ""}},
                {{"camera", "cam3"}, {"found", false}, {"points", 0}, {"reason", "no grid"}}}},
              {"unavailable_cameras", {{"cam3", "missing at start: no camera with serial 4011"}}},
              {"lamp", "bad"},
              {"lamp_wired", false},
              {"committed",
               {{"revision", 7},
                {"session_id", "20261214-101010"},
                {"created", "2026-12-14T10:12:00Z"},
                {"method", "R"}}}}}};
  });
  const CliRun s = run("status --socket " + sock.string());
  EXPECT_EQ(s.exit_code, 0) << s.output;
  for (const char* want :
       {"placement 2 of 6, shot 2 of 2", "session 20261215-050102",
        "camera cam3 UNAVAILABLE: missing at start: no camera with serial 4011",
        "committed: revision 7 of session 20261214-101010", "accepted views: cam1 2, cam2 1",
        "last shot: cam2 49 points, cam3 not seen (no grid)",
        "lamp: bad (no lamp_bad output wired)"})
    EXPECT_NE(s.output.find(want), std::string::npos) << want << "\n" << s.output;
  const CliRun j = run("status --json --socket " + sock.string());
  EXPECT_EQ(j.exit_code, 0);
  const auto parsed = nlohmann::json::parse(j.output, nullptr, false);
  ASSERT_FALSE(parsed.is_discarded()) << "--json prints the answer as JSON: " << j.output;
  EXPECT_EQ(parsed["status"]["committed"]["revision"], 7);
}

// watch is readable by default (no JSON line), and --json gives the raw lines for scripts.
TEST_F(Cli, WatchIsReadableByDefaultAndJsonOnRequest) {
  const auto sock = dir_->path() / "control-watch.sock";
  FakeControlSocket server(sock, [](const nlohmann::json&) -> nlohmann::json {
    return nlohmann::json::array(
        {{{"ok", true}},
         {{"event", "say"}, {"level", "info"}, {"text", "Placement 1 of 2: seat the target on A"}},
         {{"event", "capture"}, {"placement", 1}, {"shot", 1}, {"group", "A"}},
         {{"event", "shot"},
          {"accepted", true},
          {"message", "placement 1 shot 1 accepted. Next: seat it on B"},
          {"views", {{{"camera", "cam1"}, {"found", true}, {"points", 49}, {"reason", ""}}}}},
         {{"event", "ended"},
          {"session_id", "s1"},
          {"outcome", "committed"},
          {"committed_revision", 3},
          {"message", "committed revision 3"},
          {"lamp", "good"}}});
  });
  const CliRun w = run("watch --socket " + sock.string());
  EXPECT_EQ(w.exit_code, 0) << w.output;
  EXPECT_EQ(w.output.find('{'), std::string::npos) << "no raw JSON by default:\n" << w.output;
  for (const char* want :
       {"Placement 1 of 2: seat the target on A", "capturing placement 1 shot 1 (group A)",
        "  seen: cam1 49 points", "session s1 ended: committed (revision 3) [lamp good]"})
    EXPECT_NE(w.output.find(want), std::string::npos) << want << "\n" << w.output;
  const CliRun j = run("watch --json --socket " + sock.string());
  EXPECT_EQ(j.exit_code, 0);
  int lines = 0;
  std::istringstream in(j.output);
  for (std::string l; std::getline(in, l); ++lines)
    EXPECT_FALSE(nlohmann::json::parse(l, nullptr, false).is_discarded()) << l;
  EXPECT_EQ(lines, 5) << j.output;
}

TEST_F(Cli, VersionHelpDefaultsAndMistypedCommands) {
  const CliRun v = run("--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_EQ(v.output.rfind("spancal ", 0), 0u) << v.output;
  EXPECT_NE(v.output.find('.'), std::string::npos) << v.output;
  const CliRun h = run("status --help");
  EXPECT_NE(h.output.find("/run/spancald/control.sock"), std::string::npos) << h.output;
  const CliRun hc = run("compare --help");
  EXPECT_NE(hc.output.find("--max-sigma"), std::string::npos) << hc.output;
  EXPECT_NE(hc.output.find("=5"), std::string::npos) << "default shown:\n" << hc.output;
  const CliRun typo = run("solv /nowhere");
  EXPECT_EQ(typo.exit_code, 2);
  EXPECT_NE(typo.output.find("unknown command 'solv'; did you mean 'solve'?"), std::string::npos)
      << typo.output;
  const CliRun far = run("xyzzy");
  EXPECT_EQ(far.exit_code, 2);
  EXPECT_NE(far.output.find("unknown command 'xyzzy'"), std::string::npos) << far.output;
  // Below the first word too (issue 22): a mistyped subcommand and a mistyped option.
  const CliRun nested = run("gpio lst");
  EXPECT_EQ(nested.exit_code, 2);
  EXPECT_NE(nested.output.find("spancal gpio: unknown command 'lst'; did you mean 'list'?"),
            std::string::npos)
      << nested.output;
  EXPECT_NE(nested.output.find("Run 'spancal gpio --help'"), std::string::npos) << nested.output;
  const CliRun option = run("solve /nowhere --max-rms 0.5");
  EXPECT_EQ(option.exit_code, 2);
  EXPECT_NE(option.output.find("spancal solve: unknown option '--max-rms'; did you mean "
                               "'--max-rms-px'?"),
            std::string::npos)
      << option.output;
  const CliRun spelled = run("solve /nowhere --max-rms-px=0.5 --no-leave-one-ot");
  EXPECT_EQ(spelled.exit_code, 2);
  EXPECT_NE(spelled.output.find("unknown option '--no-leave-one-ot'; did you mean "
                                "'--no-leave-one-out'?"),
            std::string::npos)
      << spelled.output;
  // A known option with '=' is not refused: the solve itself names the missing folder.
  const CliRun known = run("solve /nowhere --max-rms-px=0.5");
  EXPECT_EQ(known.output.find("unknown option"), std::string::npos) << known.output;
}

// compare fails a camera whose error is far beyond its predicted 1σ: here the ground truth of
// cam2 is moved by 5 mm, thousands of σ.
TEST_F(Cli, CompareExitsNonZeroPastTheSigmaLimit) {
  const auto d = copy("sigma");
  ASSERT_EQ(run("solve " + d.string()).exit_code, 0);
  const CliRun fine = run("compare " + d.string());
  EXPECT_EQ(fine.exit_code, 0) << fine.output;
  const auto gt = d / kGroundTruthFile;
  nlohmann::json truth;
  std::ifstream(gt) >> truth;
  ASSERT_TRUE(truth.contains("cameras")) << truth.dump();
  bool moved = false;
  for (auto& c : truth["cameras"])  // T_base_cam: 4x4 rows, translation in column 3 (mm)
    if (c.value("name", std::string()) == "cam2") {
      c["T_base_cam"][0][3] = c["T_base_cam"][0][3].get<double>() + 5.0;
      moved = true;
    }
  ASSERT_TRUE(moved) << "ground truth layout changed: " << truth.dump().substr(0, 400);
  std::ofstream(gt) << truth.dump(2);
  const CliRun bad = run("compare " + d.string());
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("cam2: translation error"), std::string::npos) << bad.output;
  EXPECT_EQ(run("compare " + d.string() + " --max-sigma -1").exit_code, 0)
      << "no limit: reports only";
}

TEST_F(Cli, UsageErrorsExitWithTwo) {
  EXPECT_EQ(run("simulate rod").exit_code, 2);  // --out missing
  EXPECT_EQ(run("solve").exit_code, 2);         // DIR missing
  EXPECT_EQ(run("simulate rod --out x --cameras 1").exit_code, 2);
}

TEST_F(Cli, IntrinsicsFromImagesWritesAFileTheSessionLoaderReads) {
  const CircleGridTarget target{CircleGridTargetConfig{}};
  const CameraIntrinsics truth = paperIntrinsics(0);
  const PlanarScene scene = sceneFromCircleGrid(target);
  std::string images;
  for (int k = 0; k < 11; ++k) {
    const double a = 0.25 + 0.03 * k;
    const Eigen::Vector3d axis(std::cos(k * 2.4), std::sin(k * 2.4), 0);
    RenderOptions ro;
    ro.seed = static_cast<uint64_t>(k) + 1;
    ro.noise_sigma = 1.5;
    ro.blur_sigma_px = 0.7;
    const auto file = dir_->path() / ("view" + std::to_string(k) + ".png");
    cv::imwrite(file.string(),
                render(truth, makePose(axis * a, Eigen::Vector3d(0, 0, 920)), scene, ro));
    images.append(" ").append(file.string());  // not " " + string: GCC 12 -Wrestrict at -O3
  }
  const auto out = dir_->path() / "cam.yaml";
  const CliRun r = run("intrinsics" + images + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const CameraIntrinsics c = loadIntrinsics(out);
  EXPECT_NEAR(c.fx, truth.fx, 2.0);
  EXPECT_NEAR(c.dist.k1, truth.dist.k1, 0.01);
}

TEST_F(Cli, IntrinsicsRefusesTooFewViews) {
  const CliRun r = run("intrinsics " + (dir_->path() / "good/images/p000_cam1.png").string() +
                       " --out " + (dir_->path() / "x.yaml").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("at least 10"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir_->path() / "x.yaml"));
}

}  // namespace
}  // namespace spancal
