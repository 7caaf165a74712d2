// Fuzz-style test of the configuration loader (docs/reliability.md): 1500 deterministic
// mutations of each of three valid spancald.toml files (method R, method R with every
// [tolerances] key, method L). Each parse either succeeds or throws InputError naming
// the file (anything else fails the test), none takes over 10 s, and nothing is written (the
// loader only reads: no folder, socket or file appears). And every kind of absurd value
// issue 21 found accepted, generated in variants through each seed, refused at its key.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <map>
#include <random>

#include "calib/core/error.hpp"
#include "daemon/common/config.hpp"
#include "daemon/common/config_checks.hpp"
#include "daemon_fixture.hpp"
#include "support/mutate.hpp"
#include "support/temp_dir.hpp"
#include "support/tolerance_cases.hpp"

namespace spancal::daemon {
namespace {

namespace fs = std::filesystem;

std::map<std::string, std::uintmax_t> listing(const fs::path& dir) {
  std::map<std::string, std::uintmax_t> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    out[e.path().string()] = e.is_regular_file() ? e.file_size() : 0;
  return out;
}

enum class Seed { MethodR, MethodRWithTolerances, MethodL };

std::string seedText(Seed s, const spancal::testing::TempDir& dir) {
  switch (s) {
    case Seed::MethodR:
      return spancal::testing::validConfigText(dir);
    case Seed::MethodRWithTolerances:
      return spancal::testing::validConfigText(dir) + "\n" + spancal::testing::kFullTolerancesToml;
    case Seed::MethodL:
      return spancal::testing::methodLConfigText(dir);
  }
  return {};
}

class ConfigFuzz : public ::testing::TestWithParam<Seed> {};

TEST_P(ConfigFuzz, MutatedConfigurationsAreParsedOrRefusedWithTheFileName) {
  spancal::testing::TempDir dir;
  const std::string seed = seedText(GetParam(), dir);
  const fs::path file = dir.path() / "spancald.toml";
  const auto before = listing(dir.path());
  {  // the seed itself is valid, so that the mutations test what they mean to
    const DaemonConfig c = parseConfig(seed, file);
    ASSERT_NO_THROW((void)checkEnvironment(c));
    if (GetParam() == Seed::MethodRWithTolerances) {
      ASSERT_TRUE(c.tolerances.given);
    }
  }
  std::mt19937_64 rng(4242 + static_cast<int>(GetParam()));
  const int n = 1500;
  int parsed = 0, refused = 0;
  std::string other, unnamed;
  double worst_ms = 0;
  for (int i = 0; i < n; ++i) {
    const std::string text = spancal::testing::mutate(seed, rng);
    const auto t0 = std::chrono::steady_clock::now();
    try {
      const DaemonConfig c = parseConfig(text, file);
      (void)checkEnvironment(c);
      ++parsed;
    } catch (const InputError& e) {
      ++refused;
      if (std::string(e.what()).find(file.string()) == std::string::npos && unnamed.empty())
        unnamed = "mutation " + std::to_string(i) + ": " + e.what();
    } catch (const std::exception& e) {
      if (other.empty()) other = "mutation " + std::to_string(i) + ": " + e.what();
    }
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    worst_ms = std::max(worst_ms, ms);
    ASSERT_LT(ms, 10'000) << "mutation " << i << " took more than 10 s";
  }
  EXPECT_EQ(other, "") << "an exception other than InputError escaped";
  EXPECT_EQ(unnamed, "") << "a refusal that does not name the file";
  EXPECT_GT(refused, n / 2);
  EXPECT_EQ(listing(dir.path()), before) << "the loader wrote something";
  std::printf("spancald.toml: %d mutations, %d parsed, %d refused; slowest %.1f ms\n", n, parsed,
              refused, worst_ms);
}

// The kinds issue 21 found `--check` accepting, each generated in several values: a count
// above what the target or plan has, two rod groups at one offset, absurd camera and service
// values, socket paths under /proc, /sys or inside the kept folders, a NUL in a string. Every
// variant must be refused at its key: "FILE:LINE: key:".
struct Absurd {
  std::string kind, from, to, key;
};

std::vector<Absurd> absurdVariants(const spancal::testing::TempDir& dir, bool method_l) {
  std::vector<Absurd> v;
  const std::string gates = "[gates]\nmax_rms_px = 0.4";
  const std::string cam2 = "intrinsics = \"cam2.yaml\"";
  const std::string socket = "socket = \"control.sock\"";
  const std::string trigger = "mode = \"software\"";
  auto after = [&](const std::string& kind, const std::string& anchor, const std::string& line,
                   const std::string& key) {
    v.push_back({kind, anchor, anchor + "\n" + line, key});
  };
  // A table of its own, inserted before [sessions].
  auto table = [&](const std::string& kind, const std::string& lines, const std::string& key) {
    v.push_back({kind, "[sessions]", lines + "\n[sessions]", key});
  };
  for (const char* n : method_l ? std::vector<const char*>{"11", "21", "1000"}
                                : std::vector<const char*>{"50", "100", "1000000"})
    after("min_points_per_view", gates, std::string("min_points_per_view = ") + n,
          "gates.min_points_per_view");
  table("check points", method_l ? "[check]\nmin_bar_points = 11" : "[check]\nmin_points = 50",
        method_l ? "check.min_bar_points" : "check.min_points");
  after("min_views_per_camera", gates, "min_views_per_camera = 1000", "gates.min_views_per_camera");
  if (!method_l)
    for (const char* off : {"0", "0.0", "-0.0", "0.0004"})
      v.push_back({"rod offsets", "offset_mm = 2340", std::string("offset_mm = ") + off,
                   "method.rod.group[1].offset_mm"});
  for (const char* x : {"1e12", "1e8", "10000001", "1e300"})
    after("exposure_us", cam2, std::string("exposure_us = ") + x, "camera[1].exposure_us");
  for (const char* x : {"1000000", "9217", "65536", "2147483647"})
    after("packet_size", cam2, std::string("packet_size = ") + x, "camera[1].packet_size");
  for (const char* x : {"65", "1000000"})
    after("buffer_count", cam2, std::string("buffer_count = ") + x, "camera[1].buffer_count");
  for (const char* x : {"1001", "1000000", "2147483647"}) {
    v.push_back({"history", "history = 5", std::string("history = ") + x, "output.history"});
    v.push_back({"keep", "keep = 3", std::string("keep = ") + x, "sessions.keep"});
  }
  for (const char* k : {"frame_timeout_ms", "confirm_holdoff_ms"})
    for (const char* x : {"60001", "1000000"})
      table("session waits", std::string("[session]\n") + k + " = " + x,
            std::string("session.") + k);
  for (const char* k : {"set_window_ms", "set_timeout_ms"})
    after("trigger waits", trigger, std::string(k) + " = 1000000", std::string("trigger.") + k);
  after("free_run_fps", trigger, "free_run_fps = 1e6", "trigger.free_run_fps");
  for (const char* k : {"action_device_key", "action_group_key", "action_group_mask"})
    after("32-bit keys", trigger, std::string(k) + " = 4294967296", std::string("trigger.") + k);
  after("idle_timeout_s", socket, "idle_timeout_s = 1000000", "control.idle_timeout_s");
  for (const char* x : {"64", "1000"})
    after("max_watchers", socket, std::string("max_watchers = ") + x, "control.max_watchers");
  const fs::path d = dir.path();
  for (const std::string& path :
       {std::string("/proc/c.sock"), std::string("/proc/self/c.sock"), std::string("/sys/c.sock"),
        std::string("/sys/kernel/c.sock"), (d / "out/extrinsics.yaml").string(),
        (d / "out/history/c.sock").string(), (d / "sessions/c.sock").string()})
    v.push_back({"socket path", socket, "socket = \"" + path + "\"", "control.socket"});
  for (const char* s : {"\\u0000", "a\\u0000", "\\u0000b", "a\\u0000b.sock"})
    v.push_back({"NUL", socket, std::string("socket = \"") + s + "\"", "control.socket"});
  v.push_back({"NUL", "dir = \"sessions\"", "dir = \"sess\\u0000ions\"", "sessions.dir"});
  v.push_back({"NUL", "dir = \"out\"", "dir = \"out\\u0000\"", "output.dir"});
  v.push_back({"NUL", cam2, "intrinsics = \"cam2\\u0000.yaml\"", "camera[1].intrinsics"});
  v.push_back({"NUL", "serial = \"S2\"", "serial = \"S\\u00002\"", "camera[1].serial"});
  return v;
}

TEST_P(ConfigFuzz, EveryAbsurdKindIsRefusedAtItsKey) {
  spancal::testing::TempDir dir;
  const std::string seed = seedText(GetParam(), dir);
  const fs::path file = dir.path() / "spancald.toml";
  const std::vector<Absurd> variants = absurdVariants(dir, GetParam() == Seed::MethodL);
  std::map<std::string, int> kinds;
  for (const Absurd& a : variants) {
    std::string text = seed;
    const auto at = text.find(a.from);
    ASSERT_NE(at, std::string::npos) << a.kind << ": the seed has no '" << a.from << "'";
    text.replace(at, a.from.size(), a.to);
    std::string got = "(accepted)";
    try {
      (void)parseConfig(text, file);
    } catch (const InputError& e) {
      got = e.what();
    } catch (const std::exception& e) {
      got = std::string("(not an InputError) ") + e.what();
    }
    const std::string head = file.string() + ":";
    const auto key = got.find(": " + a.key + ": ");
    const bool named =
        got.rfind(head, 0) == 0 && key != std::string::npos &&
        std::all_of(got.begin() + static_cast<long>(head.size()),
                    got.begin() + static_cast<long>(key),
                    [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }) &&
        key > head.size();
    EXPECT_TRUE(named) << a.kind << " (" << a.to << "): expected FILE:LINE: " << a.key
                       << ": …, got: " << got;
    ++kinds[a.kind];
  }
  std::printf("%zu absurd variants of %zu kinds: each refused at its key\n", variants.size(),
              kinds.size());
}

std::string seedName(const ::testing::TestParamInfo<Seed>& p) {
  switch (p.param) {
    case Seed::MethodR:
      return "MethodR";
    case Seed::MethodRWithTolerances:
      return "MethodRWithTolerances";
    case Seed::MethodL:
      return "MethodL";
  }
  return "unknown";
}

INSTANTIATE_TEST_SUITE_P(Seeds, ConfigFuzz,
                         ::testing::Values(Seed::MethodR, Seed::MethodRWithTolerances,
                                           Seed::MethodL),
                         seedName);

}  // namespace
}  // namespace spancal::daemon
