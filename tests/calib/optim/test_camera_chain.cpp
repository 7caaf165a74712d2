// Cameras chained from the base through shared placements (calib/optim/camera_chain.hpp).
#include <gtest/gtest.h>

#include "calib/optim/camera_chain.hpp"

namespace spancal {
namespace {

std::vector<std::pair<int, int>> links(const std::vector<CameraLink>& chain) {
  std::vector<std::pair<int, int>> out;
  for (const auto& l : chain) out.push_back({l.camera, l.parent});
  return out;
}

using Links = std::vector<std::pair<int, int>>;

TEST(CameraChain, LevelByLevelFromTheBaseEqualsToTheFirstReached) {
  // Base 0 sees placements 1, 2; camera 1 shares 1 with it; camera 3 shares 2; camera 2
  // shares 5 with camera 1 and 6 with camera 3: reached from 1, the first of the two.
  const std::vector<std::set<int>> p = {{1, 2}, {1, 5}, {5, 6}, {2, 6}};
  EXPECT_EQ(links(chainCameras(p, 0)), (Links{{0, -1}, {1, 0}, {3, 0}, {2, 1}}));
  // Level by level: camera 3 (level 1) before camera 2 (level 2) although 2 < 3.
  const std::vector<std::set<int>> q = {{1, 3}, {1, 2}, {2}, {3}};
  EXPECT_EQ(links(chainCameras(q, 0)), (Links{{0, -1}, {1, 0}, {3, 0}, {2, 1}}));
  // Another base: the tree is rooted there.
  EXPECT_EQ(links(chainCameras(q, 2)), (Links{{2, -1}, {1, 2}, {0, 1}, {3, 0}}));
}

TEST(CameraChain, TheParentSharingTheMostPlacementsOfTheLevel) {
  // Cameras 1 and 2 share placements with the base (level 1); camera 3 shares one placement with
  // camera 1 and three with camera 2: chained to 2, although 1 was reached first.
  const std::vector<std::set<int>> p = {{1, 2}, {1, 7}, {2, 4, 5, 6}, {4, 5, 6, 7}};
  EXPECT_EQ(links(chainCameras(p, 0)), (Links{{0, -1}, {1, 0}, {2, 0}, {3, 2}}));
  // The shortest chain first: camera 3 shares three placements with camera 2 and one with the
  // base, and hangs from the base; camera 2 (level 2) then from camera 3, not camera 1.
  const std::vector<std::set<int>> q = {{1, 9}, {1, 3}, {3, 4, 5, 6}, {9, 4, 5, 6}};
  EXPECT_EQ(links(chainCameras(q, 0)), (Links{{0, -1}, {1, 0}, {3, 0}, {2, 3}}));
}

TEST(CameraChain, UnlinkedCamerasAreAbsent) {
  // Camera 2 saw only placement 9, which no other camera saw; camera 3 saw nothing.
  const std::vector<std::set<int>> p = {{1}, {1, 4}, {9}, {}};
  EXPECT_EQ(links(chainCameras(p, 0)), (Links{{0, -1}, {1, 0}}));
  // A base that saw nothing chains no one.
  EXPECT_EQ(links(chainCameras(p, 3)), (Links{{3, -1}}));
}

TEST(CameraChain, MinimumSharedPlacements) {
  // Cameras 0 and 1 share one placement, 1 and 2 two, 0 and 2 two.
  const std::vector<std::set<int>> p = {{1, 2, 3}, {1, 4, 5}, {2, 3, 4, 5}};
  EXPECT_EQ(links(chainCameras(p, 0)), (Links{{0, -1}, {1, 0}, {2, 0}}));
  // Two required: camera 1 only through camera 2.
  EXPECT_EQ(links(chainCameras(p, 0, 2)), (Links{{0, -1}, {2, 0}, {1, 2}}));
  EXPECT_EQ(links(chainCameras(p, 0, 3)), (Links{{0, -1}}));
}

}  // namespace
}  // namespace spancal
