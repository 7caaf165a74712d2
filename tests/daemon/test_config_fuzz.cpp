// Fuzz-style test of the configuration loader (docs/reliability.md): 1500 deterministic
// mutations of each of three valid spancald.toml files (method R, method R with every
// [tolerances] key, method L). Each parse either succeeds or throws InputError naming
// the file (anything else fails the test), none takes over 10 s, and nothing is written (the
// loader only reads: no folder, socket or file appears).
#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <random>

#include "calib/core/error.hpp"
#include "daemon/spancald/config.hpp"
#include "daemon/spancald/config_checks.hpp"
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
