// Commit store: revisions, history, checksums, modes, stale temporaries and repair.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>

#include <opencv2/core.hpp>

#include "calib/core/error.hpp"
#include "calib/io/atomic_file.hpp"
#include "daemon/common/commit_store.hpp"
#include "solution_fixture.hpp"
#include "support/temp_dir.hpp"

namespace spancal::daemon {
namespace {

using spancal::testing::TempDir;
using spancal::testing::testSolution;

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(CommitStore, CommitsNumberedRevisionsWithHistoryAndChecksums) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 3});
  EXPECT_FALSE(store.current().has_value());
  for (int k = 1; k <= 5; ++k) {
    const CommitRecord r = store.commit(spancal::testing::testRecord(k, "s" + std::to_string(k)));
    EXPECT_EQ(r.revision, k);
    EXPECT_EQ(r.session_id, "s" + std::to_string(k));
  }
  const auto cur = store.current();
  ASSERT_TRUE(cur);
  EXPECT_EQ(cur->revision, 5);
  EXPECT_EQ(cur->method, "R-joint");
  EXPECT_EQ(verifyCommittedFile(dir.path() / "extrinsics.yaml").revision, 5);
  const auto hist = store.history();
  ASSERT_EQ(hist.size(), 3u);  // pruned to `history`
  EXPECT_EQ(hist[0].revision, 5);
  EXPECT_EQ(hist[2].revision, 3);
  // The YAML is still what OpenCV reads, checksum line and all.
  cv::FileStorage fs(slurp(dir.path() / "extrinsics.yaml"),
                     cv::FileStorage::READ | cv::FileStorage::MEMORY);
  cv::Mat T;
  fs["cameras"][1]["T_base_cam"] >> T;
  EXPECT_NEAR(T.at<double>(0, 3), 2340.05, 1e-9);
  // And the JSON is what calib/io reads.
  const ExtrinsicsSolution back = readExtrinsicsJson(dir.path() / "extrinsics.json");
  EXPECT_EQ(back.cameras.size(), 3u);
}

TEST(CommitStore, RevisionContinuesAcrossRestarts) {
  TempDir dir;
  { CommitStore({dir.path(), 0640, std::nullopt, 3}).commit(spancal::testing::testRecord(1, "a")); }
  CommitStore again({dir.path(), 0640, std::nullopt, 3});
  EXPECT_EQ(again.commit(spancal::testing::testRecord(2, "b")).revision, 2);
}

TEST(CommitStore, ChecksumCatchesAnyEdit) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 3});
  store.commit(spancal::testing::testRecord(1, "s"));
  for (const char* name : {"extrinsics.json", "extrinsics.yaml"}) {
    std::string text = slurp(dir.path() / name);
    EXPECT_NO_THROW(verifyCommittedJson(slurp(dir.path() / "extrinsics.json"), "x"));
    const auto at = text.find("R-joint");
    ASSERT_NE(at, std::string::npos) << name;
    text[at + 6] = 'T';  // one character; the file still parses
    EXPECT_THROW(std::string(name).ends_with("json") ? verifyCommittedJson(text, name)
                                                     : verifyCommittedYaml(text, name),
                 InputError)
        << name;
    // Truncation at every tenth byte is refused too.
    const std::string good = slurp(dir.path() / name);
    for (std::size_t n = 0; n < good.size(); n += good.size() / 10) {
      const std::string cut = good.substr(0, n);
      EXPECT_THROW(std::string(name).ends_with("json") ? verifyCommittedJson(cut, name)
                                                       : verifyCommittedYaml(cut, name),
                   InputError)
          << name << " cut at " << n;
    }
  }
}

TEST(CommitStore, FilesGetTheModeAndTheGroup) {
  TempDir dir;
  const ::gid_t gid = ::getgid();
  CommitStore store({dir.path() / "out", 0640, gid, 3});
  store.commit(spancal::testing::testRecord(1, "s"));
  struct stat st {};
  ASSERT_EQ(::stat((dir.path() / "out" / "extrinsics.json").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u);
  EXPECT_EQ(st.st_gid, gid);
  ASSERT_EQ(::stat((dir.path() / "out").c_str(), &st), 0);
  EXPECT_TRUE(st.st_mode & S_ISGID);
  ASSERT_EQ(::stat((dir.path() / "out" / "history" / "r000001" / "camera_cam2.yaml").c_str(), &st),
            0);
  EXPECT_EQ(st.st_mode & 07777, 0640u);
  EXPECT_EQ(st.st_gid, gid);
  // The revision folder: searchable by the group, set-gid inherited.
  ASSERT_EQ(::stat((dir.path() / "out" / "history" / "r000001").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 02750u);
  EXPECT_EQ(st.st_gid, gid);
}

TEST(CommitStore, StaleTemporariesRemovedAtStart) {
  TempDir dir;
  { CommitStore({dir.path(), 0640, std::nullopt, 3}).commit(spancal::testing::testRecord(1, "s")); }
  dir.write(std::string(kAtomicTempPrefix) + "extrinsics.json-123", "{partial");
  dir.write(std::string("history/") + std::string(kAtomicTempPrefix) + "r000002-9/extrinsics.json",
            "{");
  std::filesystem::create_symlink("history/r000002",
                                  dir.path() / (std::string(kAtomicTempPrefix) + "current-5"));
  CommitStore store({dir.path(), 0640, std::nullopt, 3});
  EXPECT_EQ(store.staleRemoved(), 3);  // a file, a half-written revision folder, a link
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(kAtomicTempPrefix), std::string::npos) << e.path();
  EXPECT_EQ(store.current()->revision, 1);
}

TEST(CommitStore, InterruptedCommitIsFinishedFromHistoryAtStart) {
  TempDir dir;
  {
    CommitStore s({dir.path(), 0640, std::nullopt, 3});
    s.commit(spancal::testing::testRecord(1, "one"));
    s.commit(spancal::testing::testRecord(2, "two"));
  }
  // As if killed after revision 2's folder was renamed into place, before `current` was
  // swapped.
  std::filesystem::remove(dir.path() / "current");
  std::filesystem::create_symlink("history/r000001", dir.path() / "current");
  EXPECT_EQ(verifyCommittedFile(dir.path() / "extrinsics.yaml").revision, 1);
  CommitStore store({dir.path(), 0640, std::nullopt, 3});
  EXPECT_TRUE(store.repaired());
  EXPECT_EQ(store.current()->revision, 2);
  EXPECT_EQ(verifyCommittedFile(dir.path() / "extrinsics.yaml").revision, 2);
  EXPECT_EQ(verifyCommittedFile(dir.path() / "extrinsics.json").revision, 2);
  CommitStore clean({dir.path(), 0640, std::nullopt, 3});
  EXPECT_FALSE(clean.repaired());
}

TEST(CommitStore, RefusesSolutionsThatCannotBeRight) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 3});
  store.commit(spancal::testing::testRecord(1, "good"));
  ExtrinsicsSolution bad = testSolution(2);
  bad.cameras[1].T_base_cam.translation().x() = std::nan("");
  EXPECT_THROW(store.commit(spancal::testing::recordOf(bad, "nan")), InputError);
  EXPECT_THROW(store.commit(spancal::testing::recordOf(ExtrinsicsSolution{}, "empty")), InputError);
  // Without the intrinsics its extrinsics were solved with: refused, naming the camera.
  ExtrinsicsSolution bare = testSolution(3);
  bare.cameras[2].intrinsics = CameraIntrinsics{};
  try {
    store.commit(spancal::testing::recordOf(bare, "bare"));
    ADD_FAILURE() << "committed a solution without intrinsics";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("camera 'cam3'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(store.current()->session_id, "good");
  EXPECT_EQ(store.history().size(), 1u);
}

}  // namespace
}  // namespace spancal::daemon
