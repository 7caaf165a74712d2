// [plan] free_views (issue 24): free views per camera after the placements, each refusal naming
// the file, the line and the key; the check plan and the camera-coverage rule leave them out.
#include <gtest/gtest.h>

#include <algorithm>

#include "calib/core/error.hpp"
#include "daemon/common/check_run.hpp"
#include "daemon/common/config.hpp"
#include "daemon_fixture.hpp"

namespace spancal::daemon {
namespace {

using spancal::testing::TempDir;

std::string withFreeViews(const TempDir& dir, const std::string& free_views) {
  std::string text = spancal::testing::validConfigText(dir);
  const std::string plan = "[plan]\nplacements = 4\n";
  const auto at = text.find(plan);
  EXPECT_NE(at, std::string::npos);
  return text.replace(at, plan.size(), plan + free_views + "\n");
}

std::string errorOf(const TempDir& dir, const std::string& text) {
  try {
    parseConfig(text, dir.path() / "spancald.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

#define EXPECT_HAS(msg, part) EXPECT_NE((msg).find(part), std::string::npos) << (msg)

TEST(ConfigFreeViews, CountsPerCameraFollowThePlacementsInCameraOrder) {
  TempDir dir;
  // Given out of camera order: the plan takes [[camera]]'s order (cam1's, then cam3's).
  const DaemonConfig c = parseConfig(withFreeViews(dir, "free_views = { cam3 = 2, cam1 = 3 }"),
                                     dir.path() / "spancald.toml");
  ASSERT_EQ(c.plan.size(), 4u + 5u);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_FALSE(c.plan[k].isFreeView());
  for (std::size_t k = 0; k < 5; ++k) {
    const PlanPlacement& p = c.plan[4 + k];
    EXPECT_EQ(p.free_view, static_cast<int>(k));
    ASSERT_EQ(p.shots.size(), 1u);
    EXPECT_EQ(p.shots[0].group, "");
    EXPECT_EQ(p.shots[0].cameras, std::vector<std::string>{k < 3 ? "cam1" : "cam3"});
  }
  // The table form is the same key; a camera's 0 asks for none.
  const DaemonConfig t = parseConfig(withFreeViews(dir, "[plan.free_views]\ncam2 = 1\ncam1 = 0"),
                                     dir.path() / "spancald.toml");
  ASSERT_EQ(t.plan.size(), 5u);
  EXPECT_EQ(t.plan[4].shots[0].cameras, std::vector<std::string>{"cam2"});
  // A check tests where the cameras are: its plan holds no free view.
  for (const auto& p : checkPlan(c)) EXPECT_FALSE(p.isFreeView());
}

TEST(ConfigFreeViews, MistakesAreNamedByFileLineAndKey) {
  TempDir dir;
  const auto err = [&](const std::string& f) { return errorOf(dir, withFreeViews(dir, f)); };
  EXPECT_HAS(err("free_views = { cam9 = 3 }"),
             "plan.free_views.cam9: unknown camera 'cam9' (not in [[camera]])");
  EXPECT_HAS(err("free_views = { cam1 = -1 }"),
             "plan.free_views.cam1: free views of camera "
             "'cam1': -1 is outside 0..1000");
  EXPECT_HAS(err("free_views = { cam1 = 9223372036854775807 }"), "is outside 0..1000");
  EXPECT_HAS(err("free_views = { cam1 = 600, cam2 = 600 }"),
             "plan.free_views.cam2: more than 1000 free views in all");
  EXPECT_HAS(err("free_views = { cam1 = 1.5 }"), "plan.free_views.cam1: expected an integer");
  EXPECT_HAS(err("free_views = { cam1 = nan }"), "plan.free_views.cam1: expected an integer");
  EXPECT_HAS(err("free_views = { cam1 = \"15\" }"), "plan.free_views.cam1: expected an integer");
  EXPECT_HAS(err("free_views = 15"), "plan.free_views: expected a table");
  EXPECT_HAS(err("free_views = { cam1 = 99999999999999999999 }"), "spancald.toml");
  // Each names its line.
  const std::string text = withFreeViews(dir, "\n\nfree_views = { cam9 = 3 }");
  const auto before = text.substr(0, text.find("free_views"));
  const long line = 1 + std::count(before.begin(), before.end(), '\n');
  EXPECT_HAS(errorOf(dir, text), "spancald.toml:" + std::to_string(line) + ":");
  // Method L's solver takes no free views yet.
  std::string l = spancal::testing::methodLConfigText(dir);
  const std::string plan = "[plan]\nplacements = 5\n";
  l.replace(l.find(plan), plan.size(), plan + "free_views = { cam1 = 3 }\n");
  EXPECT_HAS(errorOf(dir, l), "plan.free_views: method L does not take free views yet");
}

}  // namespace
}  // namespace spancal::daemon
