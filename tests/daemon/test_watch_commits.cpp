// `spancal watch --commits`: one line per committed revision, from the extrinsics folder alone,
// for a user who is only in the folder's group (the measurement software's spancal-read).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

#include "daemon/common/commit_store.hpp"
#include "solution_fixture.hpp"
#include "support/cannot_run.hpp"
#include "support/temp_dir.hpp"

namespace spancal::daemon {
namespace {

namespace fs = std::filesystem;
using spancal::testing::TempDir;
using spancal::testing::testSolution;

// The client as a child process, its stdout (and stderr) read line by line.
class Watcher {
 public:
  explicit Watcher(std::vector<std::string> argv) {
    int p[2];
    EXPECT_EQ(::pipe(p), 0);
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(p[1], 1);
      ::dup2(p[1], 2);
      ::close(p[0]);
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      ::execvp(args[0], args.data());
      ::_exit(127);
    }
    ::close(p[1]);
    fd_ = p[0];
  }
  ~Watcher() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    ::close(fd_);
  }
  // The next line within `ms`, or "" at a timeout or the end.
  std::string line(int ms = 10000) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    for (;;) {
      if (const auto nl = buf_.find('\n'); nl != std::string::npos) {
        const std::string l = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        return l;
      }
      const int left = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                            end - std::chrono::steady_clock::now())
                                            .count());
      pollfd p{fd_, POLLIN, 0};
      if (left <= 0 || ::poll(&p, 1, left) <= 0) return "";
      char chunk[4096];
      const ssize_t n = ::read(fd_, chunk, sizeof chunk);
      if (n <= 0) return "";
      buf_.append(chunk, static_cast<std::size_t>(n));
    }
  }
  int exitStatus() {
    int st = 0;
    ::waitpid(pid_, &st, 0);
    pid_ = -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  }

 private:
  pid_t pid_ = -1;
  int fd_ = -1;
  std::string buf_;
};

bool has(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(WatchCommits, PrintsTheCurrentRevisionThenOneLinePerCommit) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 5});
  store.commit(spancal::testing::testRecord(1, "first"));
  Watcher w({SPANCAL_BINARY, "watch", "--commits", "--dir", dir.path().string(), "--count", "3"});
  const std::string l1 = w.line();
  EXPECT_TRUE(has(l1, "revision 1  session first")) << l1;
  store.commit(spancal::testing::testRecord(2, "second"));
  const std::string l2 = w.line();
  EXPECT_TRUE(has(l2, "revision 2  session second")) << l2;
  EXPECT_TRUE(has(l2, "history/r000002")) << l2;
  store.commit(spancal::testing::testRecord(3, "third"));
  EXPECT_TRUE(has(w.line(), "revision 3  session third"));
  EXPECT_EQ(w.exitStatus(), 0);
}

TEST(WatchCommits, JsonLinesFromTheFirstCommit) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 5});
  Watcher w({SPANCAL_BINARY, "watch", "--commits", "--json", "--dir", dir.path().string(),
             "--count", "1"});
  // Nothing committed yet: nothing printed until the first commit.
  EXPECT_EQ(w.line(300), "");
  store.commit(spancal::testing::testRecord(1, "one"));
  const std::string l = w.line();
  const auto j = nlohmann::json::parse(l);
  EXPECT_EQ(j["event"], "commit");
  EXPECT_EQ(j["revision"], 1);
  EXPECT_EQ(j["session_id"], "one");
  EXPECT_EQ(w.exitStatus(), 0);
}

TEST(WatchCommits, AMissingFolderIsNamed) {
  Watcher w({SPANCAL_BINARY, "watch", "--commits", "--dir", "/nonexistent/extrinsics"});
  const std::string l = w.line();
  EXPECT_TRUE(has(l, "/nonexistent/extrinsics: cannot watch")) << l;
  EXPECT_NE(w.exitStatus(), 0);
}

// As the measurement software runs it: a user in the folder's group only. Needs root (to make
// the users); a negative control shows the permissions are what lets it read.
TEST(WatchCommits, WorksForAUserInTheReadOnlyGroupOnly) {
  if (::geteuid() != 0 || std::system("command -v setpriv >/dev/null 2>&1") != 0) {
    SPANCAL_CANNOT_RUN("needs root and setpriv to run as another user");
  }
  TempDir dir;
  fs::permissions(dir.path(), fs::perms(0755));
  const std::uint32_t read_gid = 4243;  // stands in for spancal-read
  const fs::path out = dir.path() / "extrinsics";
  CommitStore store({out, 0640, read_gid, 5});
  store.commit(spancal::testing::testRecord(1, "one"));
  auto as = [&](const std::string& gid) {
    return std::vector<std::string>{
        "setpriv", "--reuid=4242", "--regid=" + gid, "--clear-groups", SPANCAL_BINARY,
        "watch",   "--commits",    "--dir",          out.string(),     "--count",
        "2"};
  };
  Watcher member(as(std::to_string(read_gid)));
  EXPECT_TRUE(has(member.line(), "revision 1  session one"));
  store.commit(spancal::testing::testRecord(2, "two"));
  EXPECT_TRUE(has(member.line(), "revision 2  session two"));
  EXPECT_EQ(member.exitStatus(), 0);
  Watcher stranger(as("4244"));
  EXPECT_TRUE(has(stranger.line(), "cannot watch"));
  EXPECT_NE(stranger.exitStatus(), 0);
}

}  // namespace
}  // namespace spancal::daemon
