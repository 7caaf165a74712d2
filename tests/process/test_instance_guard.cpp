// spancald never deletes what it does not own and never runs twice on one configuration
// (docs/reliability.md "The socket path and a second instance"): the real binary, started by
// the test with absent cameras (no namespace or camera needed).
//   - a control socket path naming a regular file: the start and --check are refused naming
//     the path and what it is, and the file survives byte for byte;
//   - a second instance on the same configuration is refused naming the first's pid, and so is
//     one on another output folder but the same socket; the first keeps answering;
//   - the socket left by a killed instance (nobody answers on it) is replaced at the next start.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include <nlohmann/json.hpp>

#include "tests/daemon/spancald_process.hpp"

namespace spancal::daemon {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using spancal::testing::absentCamerasConfig;
using spancal::testing::ControlClient;
using spancal::testing::readWhole;
using spancal::testing::SpancaldChild;
using spancal::testing::TempDir;

fs::path writeConfig(const TempDir& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir.path() / name;
  std::ofstream(p) << text;
  return p;
}

std::pair<int, std::string> run(const std::string& cmd) {
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  char b[512];
  while (std::fgets(b, sizeof b, p)) out += b;
  const int st = ::pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

bool isSocket(const fs::path& p) {
  struct stat st {};
  return ::lstat(p.c_str(), &st) == 0 && S_ISSOCK(st.st_mode);
}

TEST(InstanceGuard, ARegularFileAtTheSocketPathIsRefusedAndSurvives) {
  TempDir dir;
  const fs::path victim = dir.path() / "precious.yaml";
  const std::string content = "# a file someone cares about\nrevision: 7\n";
  std::ofstream(victim) << content;
  const fs::path cfg = writeConfig(dir, "spancald.toml", absentCamerasConfig(dir, victim.string()));
  const auto check = run(std::string(SPANCALD_BIN) + " --check --config " + cfg.string());
  EXPECT_EQ(check.first, 1) << check.second;
  EXPECT_NE(check.second.find(victim.string() + " is a regular file, not a socket"),
            std::string::npos)
      << check.second;

  SpancaldChild d(SPANCALD_BIN, cfg, dir.path() / "spancald.log");
  EXPECT_EQ(d.exitCode(std::chrono::seconds(60)), 1) << d.log();
  EXPECT_NE(d.log().find(victim.string() + " is a regular file"), std::string::npos) << d.log();
  EXPECT_EQ(readWhole(victim), content) << "the file was changed";
  EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(victim)));

  // The committed file itself as the socket (the issue's case): --check names the folder.
  const std::string inside = (dir.path() / "out" / "extrinsics.yaml").string();
  const fs::path cfg2 = writeConfig(dir, "inside.toml", absentCamerasConfig(dir, inside));
  const auto r = run(std::string(SPANCALD_BIN) + " --check --config " + cfg2.string());
  EXPECT_EQ(r.first, 1) << r.second;
  EXPECT_TRUE(std::regex_search(r.second, std::regex(R"(inside\.toml:\d+: control\.socket: )")))
      << r.second;
  EXPECT_NE(r.second.find("is inside output.dir"), std::string::npos) << r.second;
}

TEST(InstanceGuard, ASecondInstanceIsRefusedAndTheFirstKeepsAnswering) {
  TempDir dir;
  const std::string socket = (dir.path() / "control.sock").string();
  const std::string text = absentCamerasConfig(dir, socket);
  const fs::path cfg = writeConfig(dir, "spancald.toml", text);
  SpancaldChild first(SPANCALD_BIN, cfg, dir.path() / "first.log");
  ASSERT_TRUE(first.answers(socket)) << first.log();
  const std::string first_pid = "pid " + std::to_string(first.pid());

  // The same configuration: the output folder's lock, taken before any camera is opened.
  SpancaldChild second(SPANCALD_BIN, cfg, dir.path() / "second.log");
  EXPECT_EQ(second.exitCode(std::chrono::seconds(60)), 1) << second.log();
  EXPECT_NE(second.log().find("is in use by another spancald (" + first_pid + ")"),
            std::string::npos)
      << second.log();
  EXPECT_NE(second.log().find("output.dir"), std::string::npos) << second.log();

  // Another output and sessions folder, the same socket: the socket answers, so it is not
  // taken over; the message names the process answering on it.
  std::string other = text;
  other.replace(other.find("dir = \"out\""), 11, "dir = \"out2\"");
  other.replace(other.find("dir = \"sessions\""), 16, "dir = \"sessions2\"");
  const fs::path cfg2 = writeConfig(dir, "other.toml", other);
  SpancaldChild third(SPANCALD_BIN, cfg2, dir.path() / "third.log");
  EXPECT_EQ(third.exitCode(std::chrono::seconds(60)), 1) << third.log();
  EXPECT_NE(third.log().find(socket + ": another process (" + first_pid + ") answers"),
            std::string::npos)
      << third.log();

  // The first still answers, through the operator's client.
  EXPECT_TRUE(first.alive());
  EXPECT_TRUE(isSocket(socket));
  const auto status = run(std::string(SPANCAL_CLI) + " status --json --socket " + socket);
  EXPECT_EQ(status.first, 0) << status.second;
  EXPECT_NE(status.second.find("\"phase\":\"idle\""), std::string::npos) << status.second;
}

TEST(InstanceGuard, TheSocketOfAKilledInstanceIsReplaced) {
  TempDir dir;
  const std::string socket = (dir.path() / "control.sock").string();
  const fs::path cfg = writeConfig(dir, "spancald.toml", absentCamerasConfig(dir, socket));
  {
    SpancaldChild first(SPANCALD_BIN, cfg, dir.path() / "first.log");
    ASSERT_TRUE(first.answers(socket)) << first.log();
    ::kill(first.pid(), SIGKILL);
    EXPECT_EQ(first.exitCode(std::chrono::seconds(10)), 128 + SIGKILL);
  }
  ASSERT_TRUE(isSocket(socket)) << "kill -9 leaves the socket file";
  SpancaldChild again(SPANCALD_BIN, cfg, dir.path() / "again.log");
  ASSERT_TRUE(again.answers(socket)) << again.log();
  EXPECT_NE(again.log().find("removed the stale socket " + socket), std::string::npos)
      << again.log();
}

}  // namespace
}  // namespace spancal::daemon
