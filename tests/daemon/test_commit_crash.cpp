// Crash consistency of the commit store: a writer process is killed with SIGKILL at random
// moments while committing, ≥100 times, while a reader thread parses every version of the
// current files it can open. Every file the reader opens must verify (complete, checksum
// right). The negative control rewrites the file in place and must be caught.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "calib/core/error.hpp"
#include "calib/io/atomic_file.hpp"
#include "daemon/common/commit_store.hpp"

namespace spancal::daemon {
namespace {

// A fresh folder on tmpfs (/dev/shm) when there is one: kill -9 tests the process dying, not
// power loss, and fsync there costs nothing, which keeps the loop to seconds.
class ShmDir {
 public:
  ShmDir() {
    std::random_device rd;
    const std::filesystem::path base = std::filesystem::is_directory("/dev/shm")
                                           ? "/dev/shm"
                                           : std::filesystem::temp_directory_path();
    path_ = base / ("spancal-crash-" + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~ShmDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

struct ReaderCounts {
  std::atomic<int> opened{0}, verified{0}, corrupt{0};
  // Whole revisions read through one open of `current` (docs/output-format.md): every file of
  // SHA256SUMS hashed, the JSON and YAML of one revision.
  // A revision pruned while it was read (the writer commits far faster than any site) is
  // neither: its folder is gone, not mixed.
  std::atomic<int> revisions{0}, mixed{0}, pruned{0};
  int interrupted = 0;  // kills that left a temporary file: the writer died mid-write
  std::atomic<int> max_revision{0};
  std::string first_error;
};

// Starts the writer and returns its pid once it is about to write.
pid_t startWriter(const std::filesystem::path& dir, const char* mode) {
  int p[2];
  if (::pipe(p) != 0) return -1;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(p[1], 1);
    ::close(p[0]);
    ::execl(COMMIT_WRITER, COMMIT_WRITER, dir.c_str(), mode, static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(p[1]);
  char c = 0;
  const bool ok = ::read(p[0], &c, 1) == 1;
  ::close(p[0]);
  return ok ? pid : -1;
}

std::string readAt(int dirfd, const std::string& name) {
  const int fd = ::openat(dirfd, name.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(name + ": cannot open");
  std::string out;
  char buf[8192];
  for (ssize_t k; (k = ::read(fd, buf, sizeof buf)) > 0;) out.append(buf, static_cast<size_t>(k));
  ::close(fd);
  return out;
}

// Was the revision open at `dfd` pruned while it was read? Pruning renames the folder to a
// temporary name (kAtomicTempPrefix "prune-…") and then removes its files one by one, so a
// reader can miss a file while the folder still exists: its name, not only its link count, says
// it is no longer a revision (at load ~11 this race was once counted as a mixed revision).
bool beingPruned(int dfd) {
  struct stat st {};
  if (::fstat(dfd, &st) == 0 && st.st_nlink == 0) return true;
  std::error_code ec;
  const auto at = std::filesystem::read_symlink("/proc/self/fd/" + std::to_string(dfd), ec);
  return !ec && at.filename().string().find(std::string(kAtomicTempPrefix) + "prune-") == 0;
}

// One revision as a reader reads it: `current` opened once, each file relative to it.
void readRevision(const std::filesystem::path& dir, ReaderCounts& n, std::mutex& m) {
  const int dfd = ::open((dir / "current").c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) return;  // nothing committed yet
  try {
    std::istringstream manifest(readAt(dfd, "SHA256SUMS"));
    std::string line;
    int files = 0;
    while (std::getline(manifest, line)) {
      if (sha256Hex(readAt(dfd, line.substr(66))) != line.substr(0, 64))
        throw InputError(line.substr(66) + ": SHA-256 differs");
      ++files;
    }
    const CommitRecord j = verifyCommittedJson(readAt(dfd, "extrinsics.json"), "json");
    const CommitRecord y = verifyCommittedYaml(readAt(dfd, "extrinsics.yaml"), "yaml");
    if (files < 3 || j.revision != y.revision) throw InputError("files of two revisions");
    ++n.revisions;
  } catch (const InputError& e) {
    if (beingPruned(dfd)) {
      ++n.pruned;
      ::close(dfd);
      return;
    }
    ++n.mixed;
    std::lock_guard lock(m);
    if (n.first_error.empty()) n.first_error = e.what();
  }
  ::close(dfd);
}

void readLoop(const std::filesystem::path& dir, const std::atomic<bool>& stop, ReaderCounts& n,
              std::mutex& m, bool whole) {
  while (!stop.load()) {
    if (whole) readRevision(dir, n, m);
    for (const char* name : {"extrinsics.json", "extrinsics.yaml"}) {
      std::ifstream in(dir / name);
      if (!in) continue;
      std::stringstream ss;
      ss << in.rdbuf();
      ++n.opened;
      try {
        const CommitRecord r = std::string(name).ends_with("json")
                                   ? verifyCommittedJson(ss.str(), name)
                                   : verifyCommittedYaml(ss.str(), name);
        ++n.verified;
        if (r.revision > n.max_revision) n.max_revision = r.revision;
      } catch (const InputError& e) {
        ++n.corrupt;
        std::lock_guard lock(m);
        if (n.first_error.empty()) n.first_error = e.what();
      }
    }
  }
}

// When extrinsics.json last changed (the epoch when there is none).
std::filesystem::file_time_type stampOf(const std::filesystem::path& dir) {
  std::error_code ec;
  const auto t = std::filesystem::last_write_time(dir / kExtrinsicsJson, ec);
  return ec ? std::filesystem::file_time_type{} : t;
}

// The window after the writer is ready in which it is killed: 20 ms, several commits of a normal
// build, or four times what this build takes to finish its first write when that is longer (a
// commit under ASan + UBSan took longer than the whole 20 ms: no kill landed after a commit, and
// the negative control never caught a write in progress). Measured once with a writer left to
// finish its first write.
int killWindowUs(const std::filesystem::path& dir, const char* mode) {
  const auto before = stampOf(dir);
  const pid_t pid = startWriter(dir, mode);
  if (pid <= 0) return 20000;
  const auto start = std::chrono::steady_clock::now();  // from ready, as the kills are timed
  while (stampOf(dir) == before &&
         std::chrono::steady_clock::now() - start < std::chrono::seconds(20))
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  const auto first_us = std::chrono::duration_cast<std::chrono::microseconds>(
                            std::chrono::steady_clock::now() - start)
                            .count();
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return static_cast<int>(std::max<long long>(20000, 4 * first_us));
}

// Counts what the reader saw during `kills` kill -9 of the writer in `mode`.
void runKillLoop(const std::filesystem::path& dir, const char* mode, int kills, ReaderCounts& n) {
  const int window_us = killWindowUs(dir, mode);
  std::printf("%s: kills within %d us of the writer's start\n", mode, window_us);
  std::mutex m;
  std::atomic<bool> stop{false};
  const bool whole = std::string(mode) == "atomic";
  std::thread reader([&] { readLoop(dir, stop, n, m, whole); });
  std::mt19937 rng(42);
  std::uniform_int_distribution<int> delay_us(0, window_us);
  for (int k = 0; k < kills; ++k) {
    const pid_t pid = startWriter(dir, mode);
    EXPECT_GT(pid, 0) << "writer did not start: " << COMMIT_WRITER;
    if (pid <= 0) break;
    std::this_thread::sleep_for(std::chrono::microseconds(delay_us(rng)));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFSIGNALED(status)) << "writer exited by itself (status " << status << ")";
    std::error_code ec;
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir, ec))
      if (e.path().filename().string().rfind(kAtomicTempPrefix, 0) == 0) {
        ++n.interrupted;
        break;
      }
  }
  stop = true;
  reader.join();
}

TEST(CommitCrash, KillNineDuringCommitsNeverLeavesAPartialFile) {
  ShmDir dir;
  ReaderCounts n;
  runKillLoop(dir.path(), "atomic", 120, n);
  EXPECT_EQ(n.corrupt, 0) << n.first_error;
  EXPECT_EQ(n.mixed, 0) << n.first_error;
  EXPECT_GT(n.revisions, 50) << "the reader read too few whole revisions";
  EXPECT_GT(n.verified, 100) << "the reader saw too few versions for the test to mean much";
  EXPECT_GE(n.max_revision, 5) << "the writers committed too little before being killed";
  EXPECT_GE(n.interrupted, 1) << "no kill landed in the middle of a write";
  // The next start cleans what the kills left and the pair agrees.
  CommitStore store({dir.path(), 0640, std::nullopt, 5});
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(kAtomicTempPrefix), std::string::npos);
  EXPECT_EQ(verifyCommittedFile(dir.path() / "extrinsics.json").revision,
            verifyCommittedFile(dir.path() / "extrinsics.yaml").revision);
  std::printf(
      "atomic: 120 kills (%d mid-write), %d versions read, %d verified, %d corrupt; %d whole "
      "revisions read through current/, %d mixed or damaged, %d pruned while read; last "
      "revision %d\n",
      n.interrupted, n.opened.load(), n.verified.load(), n.corrupt.load(), n.revisions.load(),
      n.mixed.load(), n.pruned.load(), store.current()->revision);
}

TEST(CommitCrash, NegativeControlWriteInPlaceIsCaught) {
  ShmDir dir;
  ReaderCounts n;
  runKillLoop(dir.path(), "inplace", 30, n);
  std::printf("in place: 30 kills, %d versions read, %d corrupt (%s)\n", n.opened.load(),
              n.corrupt.load(), n.first_error.c_str());
  EXPECT_GT(n.corrupt, 0) << "the reader never saw a partial file: the test could not catch one";
}

}  // namespace
}  // namespace spancal::daemon
