// session.json's free_views (issue 24): read and written by the one session reader, every
// mistake refused naming the file, the key path, the free view and the camera.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "calib/core/error.hpp"
#include "calib/io/json_file.hpp"
#include "calib/io/session.hpp"
#include "session_fixture.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

std::string loadError(const std::filesystem::path& dir) {
  try {
    loadSession(dir);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void edit(const std::filesystem::path& dir, const std::function<void(nlohmann::json&)>& f) {
  nlohmann::json j = readJsonFile(dir / kSessionFile);
  f(j);
  std::ofstream(dir / kSessionFile) << j.dump(2);
}

nlohmann::json freeView(const std::string& camera, const std::string& image) {
  return {{"camera", camera}, {"image", image}};
}

// The small rod session with free views of both cameras (cam2's first, to show order is kept).
Session withFreeViews(const std::filesystem::path& dir) {
  Session s = testing::smallRodSession(dir);
  s.free_views = {{"cam2", "images/f000_cam2.png"},
                  {"cam1", "images/f001_cam1.png"},
                  {"cam2", "images/f002_cam2.png"}};
  saveSession(s);
  return s;
}

#define EXPECT_HAS(msg, part) EXPECT_NE((msg).find(part), std::string::npos) << (msg)

TEST(SessionFreeViews, RoundTripKeepsTheirOrder) {
  testing::TempDir dir;
  const Session s = withFreeViews(dir.path());
  const Session r = loadSession(dir.path());
  ASSERT_EQ(r.free_views.size(), 3u);
  EXPECT_EQ(r.free_views[0].camera, "cam2");
  EXPECT_EQ(r.free_views[1].camera, "cam1");
  EXPECT_EQ(r.free_views[2].image, "images/f002_cam2.png");
  EXPECT_EQ(sessionToJson(r), sessionToJson(s));
  EXPECT_EQ(sessionToJson(r)["free_views"][1], freeView("cam1", "images/f001_cam1.png"));
  // A session without free views writes none (older readers refuse the unknown key).
  EXPECT_FALSE(sessionToJson(testing::smallRodSession(dir.path())).contains("free_views"));
}

TEST(SessionFreeViews, ASessionOfFreeViewsOnlyHasNoRodNorSecondCamera) {
  testing::TempDir dir;
  Session s = testing::smallRodSession(dir.path());
  s.cameras.pop_back();
  s.rod = {};
  s.placements.clear();
  s.free_views = {{"cam1", "images/f000_cam1.png"}, {"cam1", "images/f001_cam1.png"}};
  saveSession(s);
  const nlohmann::json written = readJsonFile(dir.path() / kSessionFile);
  EXPECT_FALSE(written.contains("rod"));
  const Session r = loadSession(dir.path());
  EXPECT_EQ(r.free_views.size(), 2u);
  EXPECT_TRUE(r.placements.empty());
  try {
    requirePlacements(r);
    FAIL() << "a session of free views only was taken for a rig";
  } catch (const InputError& e) {
    EXPECT_HAS(std::string(e.what()), "no placements, only 2 free view(s)");
    EXPECT_HAS(std::string(e.what()), "spancal intrinsics --session");
  }
  edit(dir.path(), [](nlohmann::json& j) { j.erase("placements"); });
  EXPECT_EQ(loadSession(dir.path()).free_views.size(), 2u);
  // Neither placements nor free views: nothing to calibrate.
  edit(dir.path(), [](nlohmann::json& j) { j["free_views"] = nlohmann::json::array(); });
  EXPECT_HAS(loadError(dir.path()), "free_views: no placements and no free views");
  // With placements, two cameras are still needed.
  testing::TempDir rig;
  withFreeViews(rig.path());
  edit(rig.path(), [](nlohmann::json& j) { j["cameras"].erase(1); });
  EXPECT_HAS(loadError(rig.path()), "at least 2 cameras");
}

TEST(SessionFreeViews, MistakesNameTheKeyTheFreeViewAndTheCamera) {
  testing::TempDir dir;
  withFreeViews(dir.path());
  const auto refusal = [&](const std::function<void(nlohmann::json&)>& f) {
    testing::TempDir d;
    withFreeViews(d.path());
    edit(d.path(), f);
    return loadError(d.path());
  };
  EXPECT_HAS(refusal([](auto& j) { j["free_views"][1]["camera"] = "cam9"; }),
             "session.json: free_views[1].camera: free view 2: unknown camera 'cam9'");
  {  // Bytes that are no UTF-8 (the JSON library would not write them): the file's text edited.
    testing::TempDir d;
    withFreeViews(d.path());
    edit(d.path(), [](auto& j) { j["free_views"][0]["camera"] = "CAMX"; });
    std::ifstream in(d.path() / kSessionFile);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    text.replace(text.find("CAMX"), 4, std::string("c\x01\xff", 3));
    std::ofstream(d.path() / kSessionFile) << text;
    EXPECT_HAS(loadError(d.path()), "session.json");
  }
  EXPECT_HAS(refusal([](auto& j) { j["free_views"][0]["camera"] = 7; }), "free_views[0].camera");
  EXPECT_HAS(refusal([](auto& j) { j["free_views"][2]["image"] = "images/f000_cam2.png"; }),
             "free_views[2].image: free view 3: image 'images/f000_cam2.png' is listed twice");
  EXPECT_HAS(refusal([](auto& j) { j["free_views"][0]["image"] = "images/./p000_cam1.png"; }),
             "free view 1: image 'images/./p000_cam1.png' is listed twice");
  EXPECT_HAS(refusal([](auto& j) { j["free_views"][0]["image"] = "../f.png"; }),
             "free_views[0].image: '..' is not allowed");
  EXPECT_HAS(refusal([](auto& j) { j["free_views"][0]["image"] = "/etc/passwd"; }),
             "free_views[0].image: expected a path relative");
  EXPECT_HAS(refusal([](auto& j) { j["free_views"][0].erase("image"); }), "free_views[0]");
  EXPECT_HAS(refusal([](auto& j) { j["free_views"][0]["group"] = "A"; }), "free_views[0]");
  EXPECT_HAS(refusal([](auto& j) { j["free_views"] = {{"camera", "cam1"}}; }), "free_views");
  EXPECT_HAS(refusal([](auto& j) {
               j["free_views"] = nlohmann::json::array();
               for (int i = 0; i <= kMaxFreeViews; ++i)
                 j["free_views"].push_back(freeView("cam1", "f" + std::to_string(i) + ".png"));
             }),
             "free_views: 1001 free views; at most 1000");
  // A camera with no placement view: its free views would calibrate nothing the solve reports.
  EXPECT_HAS(refusal([](auto& j) {
               j["cameras"].push_back({{"name", "cam3"}, {"intrinsics", "cameras/cam1.yaml"}});
               j["free_views"][0]["camera"] = "cam3";
             }),
             "free_views[0].camera: free view 1: camera 'cam3' has no placement view");
}

TEST(SessionFreeViews, MethodLRefusesThemSayingWhy) {
  testing::TempDir dir;
  Session s = testing::smallRodSession(dir.path());
  s.method = Method::L;
  s.rod = {};
  for (auto& v : s.placements[0].views) v.group.clear();
  saveSession(s);
  ASSERT_EQ(loadError(dir.path()), "");
  edit(dir.path(), [](auto& j) {
    j["free_views"] = nlohmann::json::array({freeView("cam1", "images/f000_cam1.png")});
  });
  EXPECT_HAS(loadError(dir.path()), "free_views: method L does not take free views yet");
}

TEST(SessionFreeViews, TheirImagesAreReadAndCheckedLikeAPlacementsImage) {
  testing::TempDir dir;
  const Session s = withFreeViews(dir.path());
  cv::imwrite((dir.path() / "images/f000_cam2.png").string(), cv::Mat(48, 64, CV_8U));
  cv::imwrite((dir.path() / "images/f001_cam1.png").string(), cv::Mat(40, 64, CV_8U));
  std::ofstream(dir.path() / "images/f002_cam2.png") << std::string("\x89PNG\x00\xff\x13", 7);
  const Session r = loadSession(dir.path());
  EXPECT_EQ(loadViewImage(r, r.free_views[0].camera, r.free_views[0].image).cols, 64);
  const auto error = [&](const SessionFreeView& f) {
    try {
      loadViewImage(r, f.camera, f.image);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string size = error(r.free_views[1]);
  EXPECT_HAS(size, "f001_cam1.png (camera 'cam1'): image is 64x40");
  EXPECT_HAS(error(r.free_views[2]), "f002_cam2.png (camera 'cam2'): not a readable image");
  std::filesystem::remove(dir.path() / "images/f000_cam2.png");
  EXPECT_HAS(error(r.free_views[0]), "f000_cam2.png");
}

}  // namespace
}  // namespace spancal
