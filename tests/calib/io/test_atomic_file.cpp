#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "calib/core/error.hpp"
#include "calib/io/atomic_file.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(AtomicFile, ReplacesContentAndLeavesNoTemporary) {
  testing::TempDir dir;
  const auto f = dir.path() / "out.json";
  writeFileAtomically(f, "old");
  writeFileAtomically(f, "new content");
  EXPECT_EQ(slurp(f), "new content");
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

TEST(AtomicFile, AppliesTheRequestedMode) {
  testing::TempDir dir;
  const auto f = dir.path() / "out.yaml";
  writeFileAtomically(f, "x", 0640);
  const auto perms = std::filesystem::status(f).permissions();
  EXPECT_EQ(perms & std::filesystem::perms::all, std::filesystem::perms::owner_read |
                                                     std::filesystem::perms::owner_write |
                                                     std::filesystem::perms::group_read);
}

TEST(AtomicFile, FailureLeavesTheTargetUntouched) {
  testing::TempDir dir;
  const auto f = dir.path() / "out.json";
  writeFileAtomically(f, "committed");
  EXPECT_THROW(writeFileAtomically(dir.path() / "no-such-dir" / "out.json", "x"), InputError);
  EXPECT_EQ(slurp(f), "committed");
}

TEST(AtomicFile, RemovesStaleTemporariesOnly) {
  testing::TempDir dir;
  dir.write(std::string(kAtomicTempPrefix) + "out.json-123", "partial");
  dir.write("keep.json", "{}");
  EXPECT_EQ(removeStaleTemporaries(dir.path()), 1);
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "keep.json"));
}

}  // namespace
}  // namespace spancal
