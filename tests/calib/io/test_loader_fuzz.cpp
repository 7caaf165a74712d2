// Fuzz-style test of the session loader (docs/reliability.md): 1000 deterministic mutations
// of a valid session.json and 300 of an intrinsics file. Each load either succeeds or throws
// InputError (anything else — another exception, a crash — fails), none takes over 10 s, and
// the loader writes nothing.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <map>
#include <thread>

#include "calib/core/error.hpp"
#include "calib/io/input_file.hpp"
#include "calib/io/intrinsics_file.hpp"
#include "calib/io/session.hpp"
#include "calib/io/session_fixture.hpp"
#include "support/mutate.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

namespace fs = std::filesystem;

// Every file under dir with its size and time, but `skip` (the file the test rewrites).
std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> snapshot(
    const fs::path& dir, const fs::path& skip) {
  std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.path() == skip) continue;
    out[e.path().string()] = {e.is_regular_file() ? e.file_size() : 0, e.last_write_time()};
  }
  return out;
}

// Aborts the binary when one iteration runs over 10 s: a hang is a failure, not a timeout.
class HangGuard {
 public:
  HangGuard()
      : thread_([this] {
          while (!stop_) {
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
            const auto started = started_ns_.load();
            if (started && now() - started > 10'000'000'000LL) {
              std::fprintf(stderr, "FAIL: mutation %d hung for more than 10 s\n", index_.load());
              std::_Exit(1);
            }
          }
        }) {}
  ~HangGuard() {
    stop_ = true;
    thread_.join();
  }
  void begin(int i) {
    index_ = i;
    started_ns_ = now();
  }
  void end() { started_ns_ = 0; }

 private:
  static std::int64_t now() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
  std::atomic<bool> stop_{false};
  std::atomic<std::int64_t> started_ns_{0};
  std::atomic<int> index_{0};
  std::thread thread_;
};

TEST(LoaderFuzz, SessionJsonMutations) {
  testing::TempDir dir;
  testing::smallRodSession(dir.path());
  const fs::path file = dir.path() / kSessionFile;
  const std::string seed = readInputFile(file, 1 << 20, "seed");
  const auto before = snapshot(dir.path(), file);
  std::mt19937_64 rng(20261215);
  int loaded = 0, refused = 0;
  std::string other;
  HangGuard guard;
  const int n = 1000;
  for (int i = 0; i < n; ++i) {
    const std::string text = testing::mutate(seed, rng);
    std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
    guard.begin(i);
    try {
      const Session s = loadSession(dir.path());
      for (const auto& p : s.placements)
        for (const auto& v : p.views) (void)loadViewImage(s, v);
      ++loaded;
    } catch (const InputError& e) {
      ++refused;
      EXPECT_NO_THROW((void)nlohmann::json(std::string(e.what())).dump())
          << "message is not valid UTF-8";
    } catch (const std::exception& e) {
      if (other.empty()) other = "mutation " + std::to_string(i) + ": " + e.what();
    }
    guard.end();
  }
  EXPECT_EQ(other, "") << "an exception other than InputError escaped";
  EXPECT_EQ(loaded + refused, n);
  EXPECT_GT(refused, n / 2);  // the mutations do break most files
  EXPECT_EQ(snapshot(dir.path(), file), before) << "the loader wrote or removed a file";
  std::printf("session.json: %d mutations, %d loaded, %d refused with InputError\n", n, loaded,
              refused);
}

// Every value of a JSON document, by pointer.
void leaves(const nlohmann::json& j, const nlohmann::json::json_pointer& at,
            std::vector<nlohmann::json::json_pointer>& out) {
  out.push_back(at);
  if (j.is_object())
    for (const auto& [k, v] : j.items()) leaves(v, at / k, out);
  if (j.is_array())
    for (std::size_t i = 0; i < j.size(); ++i) leaves(j[i], at / i, out);
}

// Valid JSON, wrong values: each value replaced by a hostile one, removed, or its array
// element repeated — the loader's checks (not the parser's) must refuse them.
TEST(LoaderFuzz, SessionValueMutations) {
  testing::TempDir dir;
  testing::smallRodSession(dir.path());
  const fs::path file = dir.path() / kSessionFile;
  const nlohmann::json seed = nlohmann::json::parse(readInputFile(file, 1 << 20, "seed"));
  std::vector<nlohmann::json::json_pointer> paths;
  leaves(seed, nlohmann::json::json_pointer(), paths);
  const std::vector<nlohmann::json> hostile = {
      -1,
      0,
      1000001,
      4294967296LL,
      -9223372036854775807LL,
      1e308,
      -1e308,
      0.5,
      "",
      "../../x",
      "/etc/passwd",
      nullptr,
      true,
      nlohmann::json::array(),
      nlohmann::json::object(),
      nlohmann::json::parse(std::string(60, '[') + std::string(60, ']'))};
  const auto before = snapshot(dir.path(), file);
  std::mt19937_64 rng(99);
  int loaded = 0, refused = 0;
  std::string other;
  HangGuard guard;
  const int n = 1000;
  for (int i = 0; i < n; ++i) {
    nlohmann::json j = seed;
    const auto& at = paths[std::uniform_int_distribution<std::size_t>(1, paths.size() - 1)(rng)];
    const int op = std::uniform_int_distribution<int>(0, 9)(rng);
    if (op == 0) {
      j[at.parent_pointer()].is_object()
          ? (void)j[at.parent_pointer()].erase(at.back())
          : (void)j[at.parent_pointer()].erase(static_cast<std::size_t>(std::stoul(at.back())));
    } else if (op == 1 && j[at.parent_pointer()].is_array()) {
      j[at.parent_pointer()].push_back(j[at]);
    } else {
      j[at] = hostile[std::uniform_int_distribution<std::size_t>(0, hostile.size() - 1)(rng)];
    }
    std::ofstream(file, std::ios::binary | std::ios::trunc) << j.dump(1);
    guard.begin(i);
    try {
      const Session s = loadSession(dir.path());
      for (const auto& p : s.placements)
        for (const auto& v : p.views) (void)loadViewImage(s, v);
      ++loaded;
    } catch (const InputError& e) {
      ++refused;
    } catch (const std::exception& e) {
      if (other.empty())
        other = "mutation " + std::to_string(i) + " at " + at.to_string() + ": " + e.what();
    }
    guard.end();
  }
  EXPECT_EQ(other, "") << "an exception other than InputError escaped";
  EXPECT_GT(refused, n / 2);
  EXPECT_EQ(snapshot(dir.path(), file), before);
  std::printf("session.json values: %d mutations, %d loaded, %d refused with InputError\n", n,
              loaded, refused);
}

TEST(LoaderFuzz, IntrinsicsMutations) {
  testing::TempDir dir;
  testing::smallRodSession(dir.path());
  const fs::path file = dir.path() / "cameras" / "cam1.yaml";
  const std::string seed = readInputFile(file, 1 << 20, "seed");
  const auto before = snapshot(dir.path(), file);
  std::mt19937_64 rng(7);
  int loaded = 0, refused = 0;
  std::string other;
  HangGuard guard;
  const int n = 300;
  for (int i = 0; i < n; ++i) {
    std::ofstream(file, std::ios::binary | std::ios::trunc) << testing::mutate(seed, rng);
    guard.begin(i);
    try {
      (void)loadIntrinsics(file);
      ++loaded;
    } catch (const InputError&) {
      ++refused;
    } catch (const std::exception& e) {
      if (other.empty()) other = "mutation " + std::to_string(i) + ": " + e.what();
    }
    guard.end();
  }
  EXPECT_EQ(other, "");
  EXPECT_GT(refused, n / 2);
  EXPECT_EQ(snapshot(dir.path(), file), before);
  std::printf("intrinsics: %d mutations, %d loaded, %d refused with InputError\n", n, loaded,
              refused);
}

}  // namespace
}  // namespace spancal
