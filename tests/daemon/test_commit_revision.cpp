// Commit store: a revision is a folder of camera models with a SHA256SUMS manifest that
// `sha256sum -c` checks, made current in one step; the old layout is migrated.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/inotify.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include <opencv2/core.hpp>

#include "calib/core/error.hpp"
#include "calib/io/camera_model_file.hpp"
#include "calib/io/intrinsics_file.hpp"
#include "daemon/common/commit_store.hpp"
#include "mrcal_check.hpp"
#include "solution_fixture.hpp"
#include "support/cannot_run.hpp"
#include "support/temp_dir.hpp"

namespace spancal::daemon {
namespace {

namespace fs = std::filesystem;
using spancal::testing::TempDir;
using spancal::testing::testSolution;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int sha256sumCheck(const fs::path& dir) {
  const std::string cmd =
      "cd '" + dir.string() + "' && sha256sum --quiet -c SHA256SUMS >/dev/null 2>&1";
  return std::system(cmd.c_str());
}

TEST(CommitRevision, IsAFolderOfCameraModelsWithAManifestSha256sumChecks) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 3});
  store.commit(spancal::testing::testRecord(1, "one"));
  store.commit(spancal::testing::testRecord(2, "two"));
  EXPECT_TRUE(fs::is_symlink(dir.path() / "current"));
  EXPECT_EQ(fs::read_symlink(dir.path() / "current"), "history/r000002");
  EXPECT_EQ(fs::read_symlink(dir.path() / "extrinsics.json"), "current/extrinsics.json");
  EXPECT_EQ(fs::read_symlink(dir.path() / "extrinsics.yaml"), "current/extrinsics.yaml");
  const fs::path cur = dir.path() / "current";
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(cur)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{
                       "SHA256SUMS", "camera_cam1.cameramodel", "camera_cam1.yaml",
                       "camera_cam2.cameramodel", "camera_cam2.yaml", "camera_cam3.cameramodel",
                       "camera_cam3.yaml", "extrinsics.json", "extrinsics.yaml", "solution.json"}));
  // The standard tool checks it; every file is listed, the result record included.
  EXPECT_EQ(sha256sumCheck(cur), 0);
  const std::string manifest = slurp(cur / "SHA256SUMS");
  EXPECT_EQ(std::count(manifest.begin(), manifest.end(), '\n'), 9);
  EXPECT_NE(manifest.find("  solution.json\n"), std::string::npos) << manifest;
  // One byte of a camera model changed: sha256sum and the store both say so.
  std::string m = slurp(cur / "camera_cam2.yaml");
  m[m.find("camera_matrix") + 2] ^= 0x01;
  std::ofstream(cur / "camera_cam2.yaml", std::ios::binary | std::ios::trunc) << m;
  EXPECT_NE(sha256sumCheck(cur), 0);
  try {
    store.current();
    ADD_FAILURE() << "a damaged revision verified";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("camera_cam2.yaml: SHA-256 differs"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(store.currentOrNone());
  EXPECT_EQ(store.history().at(0).checksum, "");  // listed, unverified
  EXPECT_EQ(store.history().at(1).revision, 1);   // the older one still verifies
  EXPECT_NE(store.history().at(1).checksum, "");
}

TEST(CommitRevision, CameraModelFilesHoldTheIntrinsicsTheExtrinsicsGoWith) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 3});
  const ExtrinsicsSolution s = testSolution(4);
  store.commit(spancal::testing::recordOf(s, "s"));
  const fs::path cur = dir.path() / "current";
  for (const auto& c : s.cameras) {
    const fs::path f = cur / (cameraModelStem(c.camera) + ".yaml");
    cv::FileStorage fs(f.string(), cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened()) << f;
    cv::Mat K, D, T;
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> D;
    fs["T_base_cam"] >> T;
    EXPECT_EQ(K.at<double>(0, 0), c.intrinsics.fx);  // exactly: 17 digits
    EXPECT_EQ(K.at<double>(1, 2), c.intrinsics.cy);
    EXPECT_EQ(D.at<double>(0, 0), c.intrinsics.dist.k1);
    EXPECT_EQ(D.at<double>(0, 3), c.intrinsics.dist.p2);
    for (int r = 0; r < 4; ++r)
      for (int k = 0; k < 4; ++k) EXPECT_EQ(T.at<double>(r, k), c.T_base_cam.matrix()(r, k));
    EXPECT_EQ(std::string(fs["intrinsics_source"]), c.intrinsics_refined ? "refined" : "given");
    EXPECT_EQ(static_cast<int>(fs["image_width"]), 1280);
    // spancal itself reads it as an intrinsics file.
    const CameraIntrinsics back = loadIntrinsics(f);
    EXPECT_EQ(back.fx, c.intrinsics.fx);
    EXPECT_EQ(back.dist.k2, c.intrinsics.dist.k2);
  }
  // The JSON names the source and the files; the YAML carries the intrinsics too.
  const nlohmann::json j = nlohmann::json::parse(slurp(cur / "extrinsics.json"));
  EXPECT_EQ(j["cameras"][1]["intrinsics"]["source"], "refined");
  EXPECT_EQ(j["cameras"][0]["intrinsics"]["source"], "given");
  EXPECT_EQ(j["cameras"][1]["model_files"]["mrcal"], "camera_cam2.cameramodel");
  const ExtrinsicsSolution back = readExtrinsicsJson(cur / "extrinsics.json");
  EXPECT_TRUE(back.cameras[1].intrinsics_refined);
  EXPECT_EQ(back.cameras[2].intrinsics.fx, s.cameras[2].intrinsics.fx);
  cv::FileStorage y(slurp(cur / "extrinsics.yaml"),
                    cv::FileStorage::READ | cv::FileStorage::MEMORY);
  EXPECT_EQ(std::string(y["cameras"][1]["intrinsics_source"]), "refined");
  cv::Mat K;
  y["cameras"][2]["camera_matrix"] >> K;
  EXPECT_EQ(K.at<double>(0, 0), s.cameras[2].intrinsics.fx);
}

TEST(CommitRevision, RtCamRefIsTheInverseOfTBaseCam) {
  const Pose T = makePose(Eigen::Vector3d(0.01, -0.2, 0.03), Eigen::Vector3d(2340, 5, -3));
  const auto rt = rtCamRef(T);
  const Eigen::Vector3d r = rt.head<3>();
  const Pose T_cam_base = makePose(r, rt.tail<3>());
  EXPECT_TRUE((T_cam_base * T).matrix().isIdentity(1e-12));
  const Eigen::Vector3d p_base(100, 200, 3000);
  EXPECT_LT((T_cam_base * p_base - T.inverse() * p_base).norm(), 1e-9);
}

TEST(CommitRevision, ACameraWithSkewGetsNoMrcalModelAndTheJsonSaysWhy) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 3});
  ExtrinsicsSolution s = testSolution(1);
  s.cameras[2].intrinsics.skew = -0.12;
  store.commit(spancal::testing::recordOf(s, "skew"));
  const fs::path cur = dir.path() / "current";
  EXPECT_FALSE(fs::exists(cur / "camera_cam3.cameramodel"));
  EXPECT_TRUE(fs::exists(cur / "camera_cam3.yaml"));
  ASSERT_EQ(store.lastCommitNotes().size(), 1u);
  EXPECT_NE(store.lastCommitNotes()[0].find("skew"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(slurp(cur / "extrinsics.json"));
  EXPECT_TRUE(j["cameras"][2]["model_files"]["mrcal"].is_null());
  EXPECT_NE(j["cameras"][2]["model_files"]["mrcal_omitted"].get<std::string>().find("skew"),
            std::string::npos);
  EXPECT_EQ(sha256sumCheck(cur), 0);
}

// A reader that opens `current` once reads one revision, whatever commits meanwhile.
TEST(CommitRevision, AReaderHoldingCurrentReadsOneRevision) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 3});
  store.commit(spancal::testing::testRecord(1, "one"));
  const int fd = ::open((dir.path() / "current").c_str(), O_RDONLY | O_DIRECTORY);
  ASSERT_GE(fd, 0);
  store.commit(spancal::testing::testRecord(2, "two"));
  const int f = ::openat(fd, "extrinsics.json", O_RDONLY);
  ASSERT_GE(f, 0);
  std::string text(65536, '\0');
  text.resize(static_cast<std::size_t>(::read(f, text.data(), text.size())));
  ::close(f);
  ::close(fd);
  EXPECT_EQ(verifyCommittedJson(text, "held").revision, 1);
  EXPECT_EQ(store.current()->revision, 2);
}

// The layout before revision folders: complete pairs become folders, the rest is kept aside.
TEST(CommitRevision, TheOldLayoutIsMigratedAtStart) {
  TempDir dir;
  const fs::path out = dir.path();
  ExtrinsicsSolution s = testSolution(1);
  for (int rev = 1; rev <= 3; ++rev) {
    const ExtrinsicsMetadata meta{"old" + std::to_string(rev),
                                  "2026-01-0" + std::to_string(rev) + "T00:00:00Z", rev};
    char name[16];
    std::snprintf(name, sizeof name, "r%06d", rev);
    dir.write(std::string("history/") + name + ".json", committedJson(s, meta));
    if (rev != 3) dir.write(std::string("history/") + name + ".yaml", committedYaml(s, meta));
    if (rev == 2) {
      dir.write("extrinsics.json", committedJson(s, meta));
      dir.write("extrinsics.yaml", committedYaml(s, meta));
    }
  }
  std::ofstream(out / "history" / "last_revision") << "3\n";
  CommitStore store({out, 0640, std::nullopt, 5});
  EXPECT_EQ(store.current()->revision, 2);
  EXPECT_EQ(store.current()->session_id, "old2");
  EXPECT_EQ(sha256sumCheck(out / "current"), 0);
  EXPECT_TRUE(fs::is_symlink(out / "extrinsics.json"));
  EXPECT_EQ(verifyCommittedFile(out / "extrinsics.yaml").revision, 2);
  EXPECT_TRUE(fs::exists(out / "history" / "r000001" / "SHA256SUMS"));
  // r000003.json had no YAML: kept for a person, not deleted, not a revision.
  EXPECT_TRUE(fs::exists(out / "history" / "legacy" / "r000003.json"));
  EXPECT_FALSE(fs::exists(out / "history" / "r000003.json"));
  EXPECT_FALSE(fs::exists(out / "history" / "r000001.yaml"));
  std::string log;
  for (const auto& l : store.repairLog()) log += l + "\n";
  EXPECT_NE(log.find("migrated revision 2"), std::string::npos) << log;
  EXPECT_NE(log.find("moved to history/legacy/r000003.json"), std::string::npos) << log;
  // Numbers go on above the old ones.
  EXPECT_EQ(store.commit(spancal::testing::testRecord(5, "new")).revision, 4);
  CommitStore again({out, 0640, std::nullopt, 5});
  EXPECT_TRUE(again.repairLog().empty());
}

// What systemd's PathChanged= on the folder sees (its inotify mask for PATH_CHANGED): during a
// commit the only change to <dir> itself is the new `current` moved in, after the revision is
// complete — so the example .path unit starts its service once per revision, never early.
TEST(CommitRevision, ACommitChangesTheFolderOnlyByMovingCurrentIn) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 2});
  store.commit(
      spancal::testing::testRecord(1, "one"));  // the first also makes the extrinsics.* links
  const int fd = ::inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
  ASSERT_GE(fd, 0);
  const std::uint32_t path_changed = IN_DELETE_SELF | IN_MOVE_SELF | IN_ATTRIB | IN_CLOSE_WRITE |
                                     IN_CREATE | IN_DELETE | IN_MOVED_FROM | IN_MOVED_TO;
  ASSERT_GE(::inotify_add_watch(fd, dir.path().c_str(), path_changed), 0);
  std::vector<std::string> seen;
  for (int k = 2; k <= 4; ++k) {  // 3 and 4 prune as well (history = 2)
    store.commit(spancal::testing::testRecord(k, "s" + std::to_string(k)));
    alignas(inotify_event) char buf[4096];
    for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;)
      for (ssize_t at = 0; at < n;) {
        const auto* e = reinterpret_cast<const inotify_event*>(buf + at);
        seen.push_back(std::string(e->len ? e->name : "<dir>") +
                       ((e->mask & IN_MOVED_TO) ? " moved in" : " other"));
        at += static_cast<ssize_t>(sizeof(inotify_event) + e->len);
      }
    EXPECT_EQ(seen, std::vector<std::string>{"current moved in"}) << "commit " << k;
    seen.clear();
  }
  ::close(fd);
}

// The reading examples of docs/output-format.md, as a reader runs them: both verify the
// manifest and load every camera; both refuse a damaged revision.
std::string run(const std::string& cmd, int* rc) {
  std::string out;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  *rc = ::pclose(p);
  return out;
}

TEST(CommitRevision, TheReadingExamplesCheckTheManifestAndLoadEveryCamera) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 3});
  const ExtrinsicsSolution s = testSolution(1);
  store.commit(spancal::testing::recordOf(s, "s"));
  int rc = 0;
  std::string out = run(std::string(READ_REVISION_EXAMPLE) + " " + dir.path().string(), &rc);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("verified"), std::string::npos) << out;
  EXPECT_NE(out.find("cam2 (refined): fx 1601 fy 1601.5"), std::string::npos) << out;
  EXPECT_NE(out.find("cam3 (given): fx 1602"), std::string::npos) << out;
  const std::string py = std::string(spancal::testing::mrcalPython()) + " " + READ_REVISION_PY;
  out = run(py + " " + dir.path().string(), &rc);
  spancal::testing::MrcalProjection probe;
  probe.available = out.find("No module named 'mrcal'") == std::string::npos;
  probe.error = out;
  const bool mrcal = spancal::testing::requireMrcal(probe);
  if (mrcal) {
    EXPECT_EQ(rc, 0) << out;
    EXPECT_NE(out.find("camera_cam2.cameramodel (LENSMODEL_OPENCV5): fx 1601 fy 1601.5"),
              std::string::npos)
        << out;
    // Its T_base_cam from rt_cam_ref is the committed one.
    const auto line = out.find("camera_cam2.cameramodel");
    const auto t = out.find(" t ", line);
    ASSERT_NE(t, std::string::npos) << out;
    EXPECT_NEAR(std::stod(out.substr(t + 3)), s.cameras[1].T_base_cam.translation().x(), 1e-9)
        << out;
  }
  std::string m = slurp(dir.path() / "current" / "camera_cam3.yaml");
  m[m.size() / 2] ^= 0x01;
  std::ofstream(dir.path() / "current" / "camera_cam3.yaml", std::ios::binary | std::ios::trunc)
      << m;
  out = run(std::string(READ_REVISION_EXAMPLE) + " " + dir.path().string(), &rc);
  EXPECT_NE(rc, 0) << out;
  EXPECT_NE(out.find("camera_cam3.yaml: damaged"), std::string::npos) << out;
  if (mrcal) {
    out = run(py + " " + dir.path().string(), &rc);
    EXPECT_NE(rc, 0) << out;
    EXPECT_NE(out.find("camera_cam3.yaml: damaged"), std::string::npos) << out;
  } else {
    SPANCAL_CANNOT_RUN("python3-mrcal is not installed: the Python example did not run");
  }
}

// python3-mrcal on the committed .cameramodel: the same projection as spancal's camera model.
TEST(CommitRevision, MrcalProjectsAsSpancalDoes) {
  TempDir dir;
  CommitStore store({dir.path(), 0640, std::nullopt, 3});
  const ExtrinsicsSolution s = testSolution(2);
  store.commit(spancal::testing::recordOf(s, "s"));
  const CameraExtrinsics& c = s.cameras[2];
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d p_cam((i % 10 - 4.5) * 60.0, (i / 10 - 4.5) * 50.0, 1500.0 + 10 * i);
    p.push_back(c.T_base_cam * p_cam);
  }
  const auto m = spancal::testing::mrcalProject(dir.path() / "current" / "camera_cam3.cameramodel",
                                                p, dir.path());
  if (!spancal::testing::requireMrcal(m)) SPANCAL_CANNOT_RUN("python3-mrcal is not installed");
  ASSERT_EQ(m.px.size(), 100u) << m.error;
  double worst = 0;
  for (int i = 0; i < 100; ++i)
    worst = std::max(worst,
                     (m.px[static_cast<std::size_t>(i)] -
                      c.intrinsics.project(c.T_base_cam.inverse() * p[static_cast<std::size_t>(i)]))
                         .norm());
  EXPECT_LT(worst, 1e-6);
  EXPECT_EQ(m.width, 1280);
  EXPECT_EQ(m.intrinsics.at(4), c.intrinsics.dist.k1);
}

}  // namespace
}  // namespace spancal::daemon
