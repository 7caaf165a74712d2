// Reliability of the service's inputs and state (docs/reliability.md): configuration
// validation (NaN/Inf, negative numbers, a GPIO line twice, modes, paths, socket), the commit
// store's repair (checksums decide, never a rollback, revision numbers never reused, pruning
// that finishes), session pruning that touches only its own folders, the capture path
// answering when the trigger, the frame source or a detector throws, and the rig waiting as
// long as frame_timeout_ms for a late first frame.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <thread>

#include "acquire/fake_camera.hpp"
#include "calib/core/error.hpp"
#include "calib/io/atomic_file.hpp"
#include "daemon/common/commit_store.hpp"
#include "daemon/common/config.hpp"
#include "daemon/common/config_checks.hpp"
#include "daemon/spancald/real_seams.hpp"
#include "daemon/spancald/service.hpp"
#include "daemon/spancald/session_recorder.hpp"
#include "daemon_fixture.hpp"
#include "solution_fixture.hpp"
#include "support/temp_dir.hpp"

namespace spancal::daemon {
namespace {

namespace fs = std::filesystem;
using spancal::testing::TempDir;

std::string edited(std::string t, const std::string& from, const std::string& to) {
  const auto at = t.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) t.replace(at, from.size(), to);
  return t;
}

std::string configError(const TempDir& dir, const std::string& text) {
  try {
    parseConfig(text, dir.path() / "spancald.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void has(const std::string& msg, const std::string& part) {
  EXPECT_NE(msg.find(part), std::string::npos) << "'" << part << "' not in: " << msg;
}

// --- configuration ---

TEST(ConfigValidation, NanAndInfAreRefusedEverywhere) {
  TempDir dir;
  const std::string good = spancal::testing::validConfigText(dir);
  EXPECT_EQ(configError(dir, good), "");
  has(configError(dir, edited(good, "max_rms_px = 0.4", "max_rms_px = nan")),
      "gates.max_rms_px: expected a finite number, got nan");
  has(configError(dir, edited(good, "max_rms_px = 0.4", "max_rms_px = inf")),
      "gates.max_rms_px: expected a finite number, got inf");
  has(configError(dir, edited(good, "offset_mm = 2340", "offset_mm = -inf")),
      "method.rod.group[1].offset_mm: expected a finite number");
  has(configError(dir, edited(good, "intrinsics = \"cam2.yaml\"",
                              "intrinsics = \"cam2.yaml\"\ngain = nan")),
      "camera[1].gain: expected a finite number, got nan");
  has(configError(dir,
                  edited(good, "direction_target = [1, 0, 0]", "direction_target = [1, nan, 0]")),
      "method.rod.direction_target[1]: expected a finite number");
  has(configError(dir, edited(good, "[gates]", "[guidance]\nmax_edge_sigma_px = inf\n[gates]")),
      "guidance.max_edge_sigma_px: expected a finite number");
  // The file's own line is named.
  has(configError(dir, edited(good, "max_rms_px = 0.4", "max_rms_px = nan")), "spancald.toml:");
}

TEST(ConfigValidation, NegativePacketDelayAndGpioLineAreRefused) {
  TempDir dir;
  const std::string good = spancal::testing::validConfigText(dir);
  has(configError(dir, edited(good, "intrinsics = \"cam2.yaml\"",
                              "intrinsics = \"cam2.yaml\"\npacket_delay_ns = -5")),
      "camera[1].packet_delay_ns: must be between 0 and 1000000000 ns");
  has(configError(dir, edited(good, "line = 3", "line = -1")),
      "gpio.input[0].line: a GPIO line offset must be between 0 and 65535");
}

TEST(ConfigValidation, TwoRolesOnOneGpioLineAreRefused) {
  TempDir dir;
  const std::string good = spancal::testing::validConfigText(dir);
  has(configError(dir, edited(good, "line = 4", "line = 3")),
      "gpio.input[1].line: line 3 of gpiochip0 is already used by role 'foot_switch'");
  has(configError(dir, edited(good, "line = 5", "line = 3")),
      "gpio.output[0].line: line 3 of gpiochip0 is already used by role 'foot_switch'");
  // The same offset on another chip is another line.
  EXPECT_EQ(configError(dir, edited(good, "line = 4", "line = 3\nchip = \"gpiochip1\"")), "");
}

TEST(ConfigValidation, OutputModeMustLetTheServiceReadAndWrite) {
  TempDir dir;
  const std::string good = spancal::testing::validConfigText(dir);
  for (const char* bad : {"0000", "0440", "0240", "0040"})
    has(configError(dir, edited(good, "mode = \"0640\"", std::string("mode = \"") + bad + "\"")),
        "output.mode: the owner (the service) must be able to read and write");
  EXPECT_EQ(configError(dir, edited(good, "mode = \"0640\"", "mode = \"0600\"")), "");
}

TEST(ConfigValidation, PathsUnderProcSysDevAreRefused) {
  TempDir dir;
  const std::string good = spancal::testing::validConfigText(dir);
  has(configError(dir, edited(good, "dir = \"out\"", "dir = \"/proc/self/extrinsics\"")),
      "/extrinsics is under /proc, not a place for files");
  has(configError(dir, edited(good, "dir = \"sessions\"", "dir = \"/sys/spancal\"")),
      "sessions.dir: /sys/spancal is under /sys");
  has(configError(dir, edited(good, "dir = \"out\"", "dir = \"/dev/shm/../null-ish\"")),
      "is under /dev");
}

TEST(ConfigValidation, OverlappingSessionAndOutputFoldersAreRefused) {
  TempDir dir;
  const std::string good = spancal::testing::validConfigText(dir);
  // Equal, the parent, and the child of output.dir.
  has(configError(dir, edited(good, "dir = \"sessions\"", "dir = \"out\"")),
      "sessions.dir: sessions.dir (");
  has(configError(dir, edited(good, "dir = \"sessions\"", "dir = \"out\"")), ") is output.dir");
  has(configError(dir, edited(good, "dir = \"sessions\"", "dir = \".\"")), "contains output.dir");
  has(configError(dir, edited(good, "dir = \"sessions\"", "dir = \"out/sessions\"")),
      "is inside output.dir");
  // Through a spelling that differs ("./out/").
  has(configError(dir, edited(good, "dir = \"sessions\"", "dir = \"./out/\"")), "is output.dir");
}

TEST(ConfigValidation, SocketPathTooLongAndMissingFolder) {
  TempDir dir;
  const std::string good = spancal::testing::validConfigText(dir);
  const std::string long_path = "/tmp/" + std::string(103, 'x');  // 108 bytes
  has(configError(dir, edited(good, "socket = \"control.sock\"", "socket = \"" + long_path + "\"")),
      "control.socket: path is 108 bytes; a Unix socket path holds at most 107");
  const std::string ok_path = "/tmp/" + std::string(102, 'x');  // 107 bytes
  EXPECT_EQ(
      configError(dir, edited(good, "socket = \"control.sock\"", "socket = \"" + ok_path + "\"")),
      "");
  const DaemonConfig missing =
      parseConfig(edited(good, "socket = \"control.sock\"",
                         "socket = \"" + (dir.path() / "gone" / "c.sock").string() + "\""),
                  dir.path() / "spancald.toml");
  const auto problems = checkEnvironment(missing);
  ASSERT_EQ(problems.size(), 1u);
  has(problems[0], "control.socket: folder");
  has(problems[0], "does not exist");
  const DaemonConfig present =
      parseConfig(edited(good, "socket = \"control.sock\"",
                         "socket = \"" + (dir.path() / "c.sock").string() + "\""),
                  dir.path() / "spancald.toml");
  EXPECT_TRUE(checkEnvironment(present).empty());
}

TEST(ConfigValidation, CountsAreBounded) {
  TempDir dir;
  const std::string good = spancal::testing::validConfigText(dir);
  has(configError(dir, edited(good, "cols = 7", "cols = 1000001")),
      "method.target.cols: 1000001 is outside 3..99");
  has(configError(dir, edited(good, "placements = 4", "placements = 100000")),
      "plan.placements: must be between 1 and 500");
  has(configError(dir, edited(good, "max_message_bytes = 4096",
                              "max_message_bytes = 4096\nmax_connections = 100000")),
      "control.max_connections: at most 1024");
}

TEST(ConfigValidation, FifoConfigurationIsRefusedNotWaitedFor) {
  TempDir dir;
  const fs::path fifo = dir.path() / "spancald.toml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string msg;
  try {
    loadConfig(fifo);
  } catch (const InputError& e) {
    msg = e.what();
  }
  has(msg, "configuration file is a FIFO");
}

// --- commit store ---

CommitStoreOptions storeAt(const TempDir& dir, int history = 5) {
  return {dir.path() / "out", 0640, std::nullopt, history};
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

void flipByte(const fs::path& p, std::size_t at) {
  std::string s = readFile(p);
  s[at % s.size()] ^= 0x04;
  std::ofstream(p, std::ios::binary | std::ios::trunc) << s;
}

// The ways the issue saw a valid revision N rolled back to N-1 at start, in the layout of
// revision folders: a revision is stored once (history/r<N>/, `current` links to it), so damage
// to it is damage to the current revision. A revision with any file that still verifies is never
// replaced by an older one; one with nothing left is (there is nothing to keep), and said so.
TEST(CommitRepair, ADamagedCurrentRevisionIsNeverRolledBackWhileAnyOfItVerifies) {
  for (const std::string& how :
       std::vector<std::string>{"flip yaml", "flip json", "delete yaml", "flip camera model"}) {
    TempDir dir;
    {
      CommitStore s(storeAt(dir));
      s.commit(spancal::testing::testRecord(1, "one"));
      s.commit(spancal::testing::testRecord(2, "two"));
    }
    const fs::path out = dir.path() / "out";
    const fs::path r2 = out / "history/r000002";
    if (how == "flip yaml") flipByte(r2 / "extrinsics.yaml", 40);
    if (how == "flip json") flipByte(r2 / "extrinsics.json", 40);
    if (how == "delete yaml") fs::remove(r2 / "extrinsics.yaml");
    if (how == "flip camera model") flipByte(r2 / "camera_cam2.cameramodel", 200);
    CommitStore store(storeAt(dir));
    EXPECT_FALSE(store.repaired()) << how;
    EXPECT_EQ(fs::read_symlink(out / "current"), "history/r000002") << how;
    EXPECT_FALSE(store.currentOrNone()) << how << ": a damaged revision verified";
    ASSERT_FALSE(store.repairLog().empty()) << how;
    has(store.repairLog().back(), "not rolled back to revision 1");
  }
  // Nothing of revision 2 left but its folder: revision 1 becomes current, and the log says why.
  TempDir dir;
  {
    CommitStore s(storeAt(dir));
    s.commit(spancal::testing::testRecord(1, "one"));
    s.commit(spancal::testing::testRecord(2, "two"));
  }
  const fs::path out = dir.path() / "out";
  fs::remove(out / "history/r000002/extrinsics.yaml");
  fs::remove(out / "history/r000002/extrinsics.json");
  CommitStore store(storeAt(dir));
  EXPECT_TRUE(store.repaired());
  EXPECT_EQ(store.current()->revision, 1);
  ASSERT_FALSE(store.repairLog().empty());
  has(store.repairLog().back(), "made revision 1 current");
}

TEST(CommitRepair, ChecksumsChooseTheNewestValidRevision) {
  TempDir dir;
  {
    CommitStore s(storeAt(dir));
    s.commit(spancal::testing::testRecord(1, "one"));
    s.commit(spancal::testing::testRecord(2, "two"));
  }
  const fs::path out = dir.path() / "out";
  // `current` names revision 1 (killed between the folder's rename and the link's): the newest
  // complete revision, 2, is made current.
  fs::remove(out / "current");
  fs::create_symlink("history/r000001", out / "current");
  {
    CommitStore store(storeAt(dir));
    EXPECT_TRUE(store.repaired());
    EXPECT_EQ(store.current()->revision, 2);
    EXPECT_EQ(verifyCommittedFile(out / "extrinsics.yaml").revision, 2);
  }
  // A newer folder name that does not verify is not chosen: revision 3's folder with a damaged
  // manifest entry stays out of use.
  fs::create_directories(out / "history/r000003");
  for (const char* f : {"extrinsics.json", "extrinsics.yaml", "SHA256SUMS"})
    fs::copy_file(out / "history/r000002" / f, out / "history/r000003" / f);
  flipByte(out / "history/r000003/SHA256SUMS", 3);
  CommitStore store(storeAt(dir));
  EXPECT_FALSE(store.repaired());
  EXPECT_EQ(store.current()->revision, 2);
  // The current link itself gone: the newest complete revision is made current.
  fs::remove(out / "current");
  CommitStore relinked(storeAt(dir));
  EXPECT_TRUE(relinked.repaired());
  EXPECT_EQ(relinked.current()->revision, 2);
}

TEST(CommitRepair, RevisionNumbersAreNeverReused) {
  TempDir dir;
  const fs::path out = dir.path() / "out";
  {
    CommitStore s(storeAt(dir));
    s.commit(spancal::testing::testRecord(1, "one"));
  }
  // Revision 2 written, but damaged before `current` moved on (its JSON gone): it is no
  // revision, yet its number is spent.
  {
    CommitStore s(storeAt(dir));
    s.commit(spancal::testing::testRecord(2, "two"));
  }
  fs::remove(out / "history/r000002/extrinsics.json");
  fs::remove(out / "current");
  fs::create_symlink("history/r000001", out / "current");
  {
    CommitStore s(storeAt(dir));
    EXPECT_EQ(s.current()->revision, 1);
    const CommitRecord r = s.commit(spancal::testing::testRecord(3, "three"));
    EXPECT_EQ(r.revision, 3) << "revision 2 was started once: its number is spent";
  }
  // Even with every trace of revisions 2 and 3 gone but the persisted mark, 3 is not given again.
  fs::remove_all(out / "history/r000003");
  fs::remove_all(out / "history/r000002");
  fs::remove(out / "current");
  fs::create_symlink("history/r000001", out / "current");
  CommitStore s(storeAt(dir));
  EXPECT_EQ(s.highWaterMark(), 3);
  EXPECT_EQ(s.commit(spancal::testing::testRecord(4, "four")).revision, 4);
}

TEST(CommitRepair, AnInterruptedPruningLeavesNothingForGood) {
  TempDir dir;
  const fs::path out = dir.path() / "out";
  {
    CommitStore s(storeAt(dir, 2));
    for (int k = 1; k <= 3; ++k) s.commit(spancal::testing::testRecord(k, "s" + std::to_string(k)));
  }
  // As if pruning had been killed while deleting revision 1 (renamed to a temporary name
  // first), and an old folder holding only part of a revision.
  fs::rename(out / "history/r000002",
             out / (std::string("history/") + std::string(kAtomicTempPrefix) + "prune-r000002-7"));
  fs::create_directories(out / "history/r000000");
  std::ofstream(out / "history/r000000/extrinsics.yaml") << "orphan";
  CommitStore s(storeAt(dir, 2));
  s.commit(spancal::testing::testRecord(4, "s4"));
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(out / "history"))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"last_revision", "r000003", "r000004"}));
}

// --- session pruning ---

TEST(SessionPruning, OnlyFoldersTheServiceCreatedAreRemoved) {
  TempDir dir;
  // sessions.dir holding other things: the extrinsics (as the setup had it), a
  // folder named like a session but not made by spancald, and five real sessions.
  const fs::path root = dir.path();
  fs::create_directories(root / "extrinsics" / "history");
  std::ofstream(root / "extrinsics" / "extrinsics.yaml") << "keep me";
  fs::create_directories(root / "20200101T000000Z");
  std::ofstream(root / "20200101T000000Z" / "notes.txt") << "someone's";
  DaemonConfig cfg = parseConfig(spancal::testing::validConfigText(dir), root / "spancald.toml");
  cfg.sessions.dir = root;
  std::vector<std::string> ids;
  for (int k = 0; k < 5; ++k) {
    const std::string id = "20261215T0000" + std::to_string(10 + k) + "Z";
    SessionRecorder rec(cfg, id);
    EXPECT_TRUE(fs::exists(rec.dir() / kSessionMarker));
    ids.push_back(id);
  }
  EXPECT_EQ(pruneSessions(root, 2, root / "extrinsics"), 3);
  EXPECT_TRUE(fs::exists(root / "extrinsics" / "extrinsics.yaml"));
  EXPECT_TRUE(fs::exists(root / "20200101T000000Z" / "notes.txt"));
  for (int k = 0; k < 5; ++k)
    EXPECT_EQ(fs::exists(root / ids[static_cast<std::size_t>(k)]), k >= 3);
  // keep = 0 still spares what is not ours, and the protected folder even if it had a marker.
  std::ofstream(root / "extrinsics" / kSessionMarker) << "";
  fs::rename(root / "extrinsics", root / "20261215T000099Z");
  EXPECT_EQ(pruneSessions(root, 0, root / "20261215T000099Z"), 2);
  EXPECT_TRUE(fs::exists(root / "20261215T000099Z" / "extrinsics.yaml"));
  EXPECT_TRUE(fs::exists(root / "20200101T000000Z"));
}

// --- the capture path ---

// Throws from capture() (as rig.trigger() or the frame source may) on request.
class ThrowingFrames : public FrameSource {
 public:
  std::atomic<int> throw_next{0};
  std::vector<CapturedImage> capture(const act::Capture& shot) override {
    if (throw_next.exchange(0)) throw std::runtime_error("trigger exploded");
    std::vector<CapturedImage> out;
    for (const auto& c : shot.cameras)
      out.push_back({c, cv::Mat(1026, 1282, CV_8UC1, cv::Scalar(9)), {}});
    return out;
  }
};

class ThrowingDetector : public TargetDetector {
 public:
  mutable std::atomic<int> throw_next{0};
  ViewOutcome detect(const std::string& camera, const cv::Mat&) const override {
    if (throw_next.load() > 0) {
      --throw_next;
      throw std::runtime_error("detector exploded");
    }
    return {camera, false, 0, "target not found: test"};
  }
};

class NoSolver : public SessionSolver {
 public:
  SolveOutcome solve(const Session&, const SessionDetections&) const override {
    SolveOutcome o;
    o.error = "not in this test";
    return o;
  }
};

TEST(CapturePath, AThrowingTriggerFrameSourceOrDetectorFailsTheShotWithTheReason) {
  TempDir dir;
  DaemonConfig cfg =
      parseConfig(spancal::testing::validConfigText(dir), dir.path() / "spancald.toml");
  cfg.control.socket = dir.path() / "c.sock";
  cfg.output.dir = dir.path() / "out";
  cfg.sessions.dir = dir.path() / "sessions";
  cfg.behaviour.confirm_holdoff = std::chrono::milliseconds(0);
  auto frames = std::make_unique<ThrowingFrames>();
  auto detector = std::make_unique<ThrowingDetector>();
  ThrowingFrames* f = frames.get();
  ThrowingDetector* d = detector.get();
  ServiceParts parts;
  parts.frames = std::move(frames);
  parts.detector = std::move(detector);
  parts.solver = std::make_unique<NoSolver>();
  // Let the warm-up detections pass before arming the detector.
  Service service(cfg, std::move(parts));
  service.start();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_EQ(service.request({{"cmd", "start"}})["ok"], true);
  auto settled = [&] {
    nlohmann::json st;
    for (int i = 0; i < 500; ++i) {
      st = service.request({{"cmd", "status"}})["status"];
      if (st.is_object() && st["phase"] != "capturing") return st;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ADD_FAILURE() << "stuck in capturing: " << st.dump();
    return st;
  };
  f->throw_next = 1;
  ASSERT_EQ(service.request({{"cmd", "confirm"}})["ok"], true);
  nlohmann::json st = settled();
  EXPECT_EQ(st["phase"], "waiting-confirm");
  has(st["message"].get<std::string>(), "rejected");
  has(st["last_views"].dump(), "capture failed: trigger exploded");
  d->throw_next = 1;
  ASSERT_EQ(service.request({{"cmd", "confirm"}})["ok"], true);
  st = settled();
  EXPECT_EQ(st["phase"], "waiting-confirm");
  has(st["last_views"].dump(), "detection failed: detector exploded");
  // And the next shot is judged normally.
  ASSERT_EQ(service.request({{"cmd", "confirm"}})["ok"], true);
  st = settled();
  has(st["last_views"].dump(), "target not found: test");
  service.stop();
}

// --- the first frame ---

// A camera whose first frame comes 600 ms after its trigger (as a real one after a start or
// a reconnect): with the rig's own 200 ms set timeout it was lost ("no frame within 200 ms")
// although frame_timeout_ms allowed 2000.
TEST(FirstFrame, ALateFirstFrameWithinFrameTimeoutIsKept) {
  acquire::fake::FakeCameraControl ctl[2];
  std::vector<acquire::CameraOpener> openers;
  acquire::RigConfig rc;
  for (int i = 0; i < 2; ++i) {
    ctl[i].camera = i;
    ctl[i].width = 64;
    ctl[i].height = 48;
    ctl[i].fill = [i](std::uint8_t* data, int w, int h, std::uint64_t n) {
      if (n == 0) std::this_thread::sleep_for(std::chrono::milliseconds(600));
      std::memset(data, 20 + i, static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
    };
    openers.push_back(acquire::fake::fake_opener("LATE-" + std::to_string(i), &ctl[i]));
    acquire::CameraConfig cc;
    cc.label = "cam" + std::to_string(i + 1);
    cc.selector = acquire::CameraSelector::parse("serial:LATE-" + std::to_string(i));
    cc.roi = acquire::Roi{0, 0, 64, 48};
    rc.cameras.push_back(cc);
  }
  rc.trigger.mode = acquire::TriggerMode::Software;
  RigFrameSource frames(rc, {"cam1", "cam2"}, std::chrono::milliseconds(2000), openers);
  ASSERT_TRUE(frames.running()) << frames.unavailable().begin()->second;
  act::Capture shot;
  shot.cameras = {"cam1", "cam2"};
  const auto t0 = std::chrono::steady_clock::now();
  const auto images = frames.capture(shot);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0)
          .count();
  ASSERT_EQ(images.size(), 2u);
  for (const auto& img : images) {
    EXPECT_EQ(img.missing, "") << img.camera;
    EXPECT_FALSE(img.image.empty()) << img.camera;
  }
  EXPECT_GE(ms, 500);
  // The next shot is prompt.
  const auto again = frames.capture(shot);
  for (const auto& img : again) EXPECT_FALSE(img.image.empty()) << img.missing;
}

}  // namespace
}  // namespace spancal::daemon
