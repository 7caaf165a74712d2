// Adversarial inputs to the offline loaders (docs/reliability.md): FIFOs, symlink loops,
// numbers beyond double, duplicate keys, huge counts, wrong types — each refused quickly with
// an InputError that names the file and the key, never a hang or an "internal error".
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <future>
#include <thread>

#include "calib/core/error.hpp"
#include "calib/io/input_file.hpp"
#include "calib/io/intrinsics_file.hpp"
#include "calib/io/json_file.hpp"
#include "calib/io/session.hpp"
#include "calib/io/session_fixture.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

// Runs f on its own thread; fails (instead of hanging the suite) when it takes over 10 s.
// Returns the InputError message ("" when f did not throw one).
std::string errorWithin10s(std::function<void()> f) {
  auto done = std::make_shared<std::promise<std::string>>();
  auto result = done->get_future();
  std::thread([f = std::move(f), done] {
    try {
      f();
      done->set_value("");
    } catch (const InputError& e) {
      done->set_value(e.what());
    } catch (const std::exception& e) {
      done->set_value(std::string("NOT AN InputError: ") + e.what());
    }
  }).detach();
  if (result.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
    ADD_FAILURE() << "hung for more than 10 s";
    std::_Exit(1);  // a blocked thread cannot be joined; end the test binary
  }
  return result.get();
}

void has(const std::string& msg, const std::string& part) {
  EXPECT_NE(msg.find(part), std::string::npos) << "'" << part << "' not in: " << msg;
}

void editJson(const fs::path& dir, const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json j = readJsonFile(dir / kSessionFile);
  edit(j);
  std::ofstream(dir / kSessionFile) << j.dump(2);
}

std::string loadError(const fs::path& dir) {
  return errorWithin10s([dir] { loadSession(dir); });
}

TEST(InputLimits, FifoImageIsRefusedNotReadForEver) {
  TempDir dir;
  const Session s = testing::smallRodSession(dir.path());
  fs::remove(dir.path() / "images/p000_cam1.png");
  ASSERT_EQ(::mkfifo((dir.path() / "images/p000_cam1.png").c_str(), 0600), 0);
  const Session loaded = loadSession(dir.path());
  const std::string msg =
      errorWithin10s([&] { loadViewImage(loaded, loaded.placements[0].views[0]); });
  has(msg, "p000_cam1.png");
  has(msg, "is a FIFO, not a regular file");
}

TEST(InputLimits, FifoSessionAndIntrinsicsFilesAreRefused) {
  TempDir dir;
  testing::smallRodSession(dir.path());
  fs::remove(dir.path() / "cameras/cam2.yaml");
  ASSERT_EQ(::mkfifo((dir.path() / "cameras/cam2.yaml").c_str(), 0600), 0);
  std::string msg = loadError(dir.path());
  has(msg, "cam2.yaml");
  has(msg, "FIFO");
  fs::remove(dir.path() / kSessionFile);
  ASSERT_EQ(::mkfifo((dir.path() / kSessionFile).c_str(), 0600), 0);
  msg = loadError(dir.path());
  has(msg, "session.json");
  has(msg, "FIFO");
}

TEST(InputLimits, DirectoryAndDeviceAreRefused) {
  TempDir dir;
  has(errorWithin10s([&] { readInputFile(dir.path(), 100, "test file"); }), "a directory");
  has(errorWithin10s([] { readInputFile("/dev/zero", 100, "test file"); }), "character device");
}

TEST(InputLimits, SymlinkLoopIsNamed) {
  TempDir dir;
  testing::smallRodSession(dir.path());
  fs::remove(dir.path() / kSessionFile);
  fs::create_symlink(dir.path() / "b", dir.path() / kSessionFile);
  fs::create_symlink(dir.path() / kSessionFile, dir.path() / "b");
  has(loadError(dir.path()), "too many levels of symbolic links");
  // The session folder itself a loop.
  fs::create_symlink(dir.path() / "loop2", dir.path() / "loop1");
  fs::create_symlink(dir.path() / "loop1", dir.path() / "loop2");
  const std::string msg = loadError(dir.path() / "loop1");
  has(msg, "loop1");
  has(msg, "symbolic links");
}

TEST(InputLimits, OversizedFileIsRefusedBeforeReading) {
  TempDir dir;
  testing::smallRodSession(dir.path());
  // Sparse: the size is there, the bytes are not; reading it would take the memory.
  ASSERT_EQ(
      ::truncate((dir.path() / kSessionFile).c_str(), static_cast<off_t>(kMaxJsonFileBytes) + 1),
      0);
  const auto t0 = std::chrono::steady_clock::now();
  const std::string msg = loadError(dir.path());
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1));
  has(msg, "more than the limit of");
}

TEST(InputLimits, NumberBeyondDoubleNamesTheFile) {
  TempDir dir;
  testing::smallRodSession(dir.path());
  std::string text = readInputFile(dir.path() / kSessionFile, 1 << 20, "t");
  const auto at = text.find("\"offset_mm\": 2340");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 17, "\"offset_mm\": 1e999");
  std::ofstream(dir.path() / kSessionFile) << text;
  const std::string msg = loadError(dir.path());
  has(msg, "session.json");
  has(msg, "rod.groups[1].offset_mm");
  has(msg, "1e999");
}

TEST(InputLimits, DuplicateKeyIsRefusedWithItsPath) {
  TempDir dir;
  testing::smallRodSession(dir.path());
  std::string text = readInputFile(dir.path() / kSessionFile, 1 << 20, "t");
  const auto at = text.find("\"cols\"");
  ASSERT_NE(at, std::string::npos);
  text.insert(at, "\"cols\": 9, ");
  std::ofstream(dir.path() / kSessionFile) << text;
  const std::string msg = loadError(dir.path());
  has(msg, "target.cols: key given twice");
}

TEST(InputLimits, DeepNestingAndInvalidUtf8AreRefusedWithValidMessages) {
  const std::string deep = std::string(500, '[') + std::string(500, ']');
  std::string msg = errorWithin10s([&] { parseJsonStrict(deep, "deep.json"); });
  has(msg, "nested deeper than 64");
  msg = errorWithin10s([] { parseJsonStrict("{\"a\": \"\xff\xfe\"}", "bytes.json"); });
  has(msg, "bytes.json:1:");
  has(msg, "\\xFF");
  // A NUL ends nlohmann's input silently; here it is an error where it stands.
  msg = errorWithin10s([] { parseJsonStrict(std::string("{}\0garbage", 10), "nul.json"); });
  has(msg, "nul.json:1:3: invalid JSON: a NUL byte");
  // The message itself is valid UTF-8: a strict dump does not throw.
  EXPECT_NO_THROW((void)nlohmann::json(msg).dump());
}

TEST(InputLimits, HugeGridIsRefusedAtOnce) {
  TempDir dir;
  testing::smallRodSession(dir.path());
  editJson(dir.path(), [](nlohmann::json& j) { j["target"]["cols"] = 1000001; });
  has(loadError(dir.path()), "target.cols: 1000001 is outside 3..99");
}

TEST(InputLimits, TooManyPlacementsAreRefused) {
  TempDir dir;
  testing::smallRodSession(dir.path());
  editJson(dir.path(), [](nlohmann::json& j) {
    const nlohmann::json one = j["placements"][0];
    for (int k = 1; k <= kMaxPlacements; ++k) {
      nlohmann::json p = one;
      p["index"] = k;
      j["placements"].push_back(p);
    }
  });
  has(loadError(dir.path()), "placements: 501 placements; at most 500");
}

TEST(InputLimits, WrongPlacementsAreRefused) {
  TempDir dir;
  testing::smallRodSession(dir.path());
  const std::string good = readInputFile(dir.path() / kSessionFile, 1 << 20, "t");
  auto tryEdit = [&](const std::function<void(nlohmann::json&)>& edit) {
    std::ofstream(dir.path() / kSessionFile) << good;
    editJson(dir.path(), edit);
    return loadError(dir.path());
  };
  has(tryEdit([](nlohmann::json& j) { j["placements"][0]["views"] = nlohmann::json::array(); }),
      "placements[0].views: a placement with no views");
  has(tryEdit([](nlohmann::json& j) { j["placements"] = nlohmann::json::array(); }),
      "placements: no placements");
  has(tryEdit([](nlohmann::json& j) { j["placements"][0]["index"] = -1; }),
      "placements[0].index: -1 is outside 0..499");
  has(tryEdit([](nlohmann::json& j) { j["placements"].push_back(j["placements"][0]); }),
      "placements[1].index: placement index 0 given twice");
  has(tryEdit([](nlohmann::json& j) {
        j["placements"][0]["views"].push_back(j["placements"][0]["views"][0]);
      }),
      "camera 'cam1' twice in this placement");
  has(tryEdit([](nlohmann::json& j) { j["placements"][0]["views"][0]["image"] = "../x.png"; }),
      "placements[0].views[0].image: '..' is not allowed");
  has(tryEdit([](nlohmann::json& j) { j["placements"][0]["views"][0]["image"] = "/etc/passwd"; }),
      "expected a path relative to the session folder");
  has(tryEdit([](nlohmann::json& j) { j["placements"][0]["index"] = 4294967296LL; }),
      "placements[0].index: integer out of range");
}

TEST(InputLimits, MethodLSessionWithRodOrGroupIsRefused) {
  TempDir dir;
  testing::smallRodSession(dir.path());
  const nlohmann::json bar = {{"type", "bar"}, {"num_points", 21}};
  editJson(dir.path(), [&](nlohmann::json& j) {
    j["method"] = "L";
    j["target"] = bar;
  });
  has(loadError(dir.path()), "rod: method L has no rod");
  editJson(dir.path(), [&](nlohmann::json& j) { j.erase("rod"); });
  has(loadError(dir.path()), "placements[0].views[0].group: method L has no pin groups");
}

TEST(InputLimits, IntrinsicsWithWrongTypesNameTheKey) {
  TempDir dir;
  const auto good = intrinsicsToYaml([] {
    CameraIntrinsics k;
    k.fx = k.fy = 1000;
    k.cx = 320;
    k.cy = 240;
    k.width = 640;
    k.height = 480;
    return k;
  }());
  auto tryText = [&](const std::string& text) {
    const fs::path f = dir.path() / "k.yaml";
    std::ofstream(f) << text;
    return errorWithin10s([f] { loadIntrinsics(f); });
  };
  EXPECT_EQ(tryText(good), "");
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
    return t;
  };
  has(tryText(replaced("image_width: 640", "image_width: abc")),
      "image_width: expected an integer number of pixels");
  has(tryText(replaced("image_width: 640", "image_width: 6.5e3")),
      "image_width: expected an integer");
  has(tryText(replaced("image_height: 480", "image_height: 1000000")),
      "image_height: 1000000 is outside 1..32768");
  has(tryText(replaced("rows: 3", "rows: 100000000")), "camera_matrix.rows");
  has(tryText(replaced("1000.,", ".nan,")), "camera_matrix: a value is not finite");
  has(tryText(std::string("\xff\xfe\x00garbage", 10)), "k.yaml");
}

}  // namespace
}  // namespace spancal
