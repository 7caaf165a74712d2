#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "calib/core/error.hpp"
#include "calib/io/json_file.hpp"
#include "calib/io/session.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

Session twoCameraRodSession(const std::filesystem::path& dir) {
  Session s;
  s.dir = dir;
  s.id = "test-session";
  s.created = "2026-12-12T12:00:00Z";
  s.method = Method::R;
  for (const char* name : {"cam1", "cam2"}) {
    SessionCamera c;
    c.name = name;
    c.intrinsics_file = std::string("cameras/") + name + ".yaml";
    c.intrinsics.fx = c.intrinsics.fy = 1601;
    c.intrinsics.cx = 32;
    c.intrinsics.cy = 24;
    c.intrinsics.width = 64;
    c.intrinsics.height = 48;
    s.cameras.push_back(c);
  }
  s.base_camera = "cam1";
  s.rod.groups = {{"A", 0, {"cam1"}}, {"B", 2340, {"cam2"}}};
  s.placements.push_back(
      {0, {{"cam1", "A", "images/p000_cam1.png"}, {"cam2", "B", "images/p000_cam2.png"}}});
  return s;
}

std::string loadError(const std::filesystem::path& dir) {
  try {
    loadSession(dir);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void editSessionJson(const std::filesystem::path& dir,
                     const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json j = readJsonFile(dir / kSessionFile);
  edit(j);
  std::ofstream(dir / kSessionFile) << j.dump(2);
}

TEST(Session, SaveLoadRoundTrip) {
  testing::TempDir dir;
  const Session s = twoCameraRodSession(dir.path());
  saveSession(s);
  const Session r = loadSession(dir.path());
  EXPECT_EQ(r.id, s.id);
  ASSERT_EQ(r.cameras.size(), 2u);
  EXPECT_EQ(r.cameras[1].intrinsics.width, 64);
  ASSERT_EQ(r.rod.groups.size(), 2u);
  EXPECT_EQ(r.rod.groups[1].offset_mm, 2340);
  ASSERT_EQ(r.placements.size(), 1u);
  EXPECT_EQ(r.placements[0].views[1].group, "B");
  EXPECT_EQ(sessionToJson(r), sessionToJson(s));
}

TEST(Session, UnknownCameraInAViewNamesThePath) {
  testing::TempDir dir;
  saveSession(twoCameraRodSession(dir.path()));
  editSessionJson(dir.path(),
                  [](nlohmann::json& j) { j["placements"][0]["views"][1]["camera"] = "cam9"; });
  const std::string msg = loadError(dir.path());
  EXPECT_NE(msg.find("placements[0].views[1].camera: unknown camera 'cam9'"), std::string::npos)
      << msg;
}

// The target and rod reader shared with spancald.toml (calib/io/spec_reader.hpp): the same
// mistakes as tests/daemon/test_config.cpp checks there, with the same words.
TEST(Session, RodAndTargetMistakesAreReadAsInTheConfig) {
  struct Case {
    std::function<void(nlohmann::json&)> edit;
    std::string expect;
  };
  const Case cases[] = {
      {[](nlohmann::json& j) { j["rod"]["groups"][1]["offset_mm"] = "far"; },
       "rod.groups[1].offset_mm: expected a number"},
      {[](nlohmann::json& j) {
         j["rod"]["direction_target"] = {0, 0, 0};
       },
       "rod.direction_target: direction must be finite and not zero"},
      {[](nlohmann::json& j) { j["rod"]["groups"][1]["name"] = "A"; },
       "rod.groups[1].name: duplicate group 'A'"},
      {[](nlohmann::json& j) { j["target"]["pitch_x_mm"] = 0; },
       "target.pitch_x_mm: must be a finite number > 0"},
  };
  for (const Case& c : cases) {
    testing::TempDir dir;
    saveSession(twoCameraRodSession(dir.path()));
    editSessionJson(dir.path(), c.edit);
    const std::string msg = loadError(dir.path());
    EXPECT_NE(msg.find(c.expect), std::string::npos) << msg;
  }
}

// The method's name and its parts of the file (calib/io/method_parts.hpp): any name but the
// table's, binary bytes included, is refused with the choices; a method's target, views and
// their groups are checked with the same words as before the parts moved out of session.cpp.
TEST(Session, MethodNameAndMethodPartsAreChecked) {
  using namespace std::string_literals;
  struct Case {
    std::function<void(nlohmann::json&)> edit;
    std::string expect;
  };
  const auto sixViews = [](nlohmann::json& j) {
    auto& views = j["placements"][0]["views"];
    for (const char* g : {"A", "B"})
      for (const char* c : {"cam1", "cam2"})
        views.push_back({{"camera", c}, {"group", g}, {"image", "x.png"}});
  };
  const Case cases[] = {
      {[](nlohmann::json& j) { j["method"] = "X"; }, R"(method: expected "R" or "L", got "X")"},
      {[](nlohmann::json& j) { j["method"] = "r"; }, R"(method: expected "R" or "L", got "r")"},
      {[](nlohmann::json& j) { j["method"] = "R\0"s; },
       R"(method: expected "R" or "L", got "R\x00")"},
      {[](nlohmann::json& j) { j["method"] = "\xc3\xbf"; },
       R"(method: expected "R" or "L", got "\xC3\xBF")"},
      {[](nlohmann::json& j) { j["method"] = 1; }, "method: expected a string"},
      {[](nlohmann::json& j) { j["target"]["type"] = "bar"; },
       R"(target.type: method R needs a "circle_grid" target)"},
      {[](nlohmann::json& j) { j["placements"][0]["views"][0]["group"] = "Z"; },
       "placements[0].views[0].group: unknown rod group 'Z'"},
      {[](nlohmann::json& j) { j["placements"][0]["views"][0].erase("group"); },
       "placements[0].views[0].group: missing required key"},
      {sixViews, "placements[0].views: more views than cameras times pin groups"},
      {[](nlohmann::json& j) {
         j["method"] = "L";
         j.erase("rod");
       },
       R"(target.type: method L needs a "bar" target)"},
  };
  for (const Case& c : cases) {
    testing::TempDir dir;
    saveSession(twoCameraRodSession(dir.path()));
    editSessionJson(dir.path(), c.edit);
    const std::string msg = loadError(dir.path());
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.expect << " | " << msg;
  }
  // Method L: one view per camera, and the limit's words say so.
  testing::TempDir dir;
  saveSession(twoCameraRodSession(dir.path()));
  editSessionJson(dir.path(), [](nlohmann::json& j) {
    j["method"] = "L";
    j.erase("rod");
    j["target"] = {{"type", "bar"}, {"num_points", 21}};
    for (auto& v : j["placements"][0]["views"]) v.erase("group");
    j["placements"][0]["views"].push_back({{"camera", "cam1"}, {"image", "x.png"}});
  });
  const std::string msg = loadError(dir.path());
  EXPECT_NE(msg.find("placements[0].views: more views than cameras"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("pin groups"), std::string::npos) << msg;
}

TEST(Session, MisspeltKeyIsRefused) {
  testing::TempDir dir;
  saveSession(twoCameraRodSession(dir.path()));
  editSessionJson(dir.path(), [](nlohmann::json& j) { j["rod"]["grups"] = 1; });
  EXPECT_NE(loadError(dir.path()).find("rod.grups: unknown key"), std::string::npos);
}

TEST(Session, MissingIntrinsicsNamesTheCamera) {
  testing::TempDir dir;
  saveSession(twoCameraRodSession(dir.path()));
  std::filesystem::remove(dir.path() / "cameras" / "cam2.yaml");
  const std::string msg = loadError(dir.path());
  EXPECT_NE(msg.find("camera 'cam2'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("cam2.yaml"), std::string::npos) << msg;
}

TEST(Session, MissingDirectoryAndBrokenTargetAreRefused) {
  EXPECT_NE(loadError("/nonexistent/session").find("not found"), std::string::npos);
  testing::TempDir dir;
  saveSession(twoCameraRodSession(dir.path()));
  editSessionJson(dir.path(), [](nlohmann::json& j) { j["target"]["cols"] = 6; });
  EXPECT_NE(loadError(dir.path()).find("odd"), std::string::npos);
}

TEST(Session, ImageOfWrongSizeNamesFileAndCamera) {
  testing::TempDir dir;
  const Session s = twoCameraRodSession(dir.path());
  saveSession(s);
  std::filesystem::create_directories(dir.path() / "images");
  cv::imwrite((dir.path() / "images/p000_cam1.png").string(),
              cv::Mat(48, 64, CV_8U, cv::Scalar(0)));
  cv::imwrite((dir.path() / "images/p000_cam2.png").string(),
              cv::Mat(40, 64, CV_8U, cv::Scalar(0)));
  const Session r = loadSession(dir.path());
  EXPECT_EQ(loadViewImage(r, r.placements[0].views[0]).cols, 64);
  try {
    loadViewImage(r, r.placements[0].views[1]);
    FAIL();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("p000_cam2.png"), std::string::npos) << msg;
    EXPECT_NE(msg.find("camera 'cam2'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("64x40"), std::string::npos) << msg;
  }
}

}  // namespace
}  // namespace spancal
