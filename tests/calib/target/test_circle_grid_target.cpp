#include <gtest/gtest.h>

#include "calib/core/error.hpp"
#include "calib/target/circle_grid_target.hpp"

namespace spancal {
namespace {

TEST(CircleGridTarget, PaperDefaultHasMarkersWhereTheFigureShowsThem) {
  const CircleGridTarget t{CircleGridTargetConfig{}};
  ASSERT_EQ(t.size(), 49);
  EXPECT_EQ(t.circle(t.smallId()).kind, CircleKind::Small);
  EXPECT_TRUE(t.circle(t.smallId()).centre_target.isZero());
  const auto& x_marker = t.circle(t.largeOnXAxisId());
  EXPECT_EQ(x_marker.kind, CircleKind::Large);
  EXPECT_DOUBLE_EQ(x_marker.centre_target.x(), 180.0);
  EXPECT_DOUBLE_EQ(x_marker.centre_target.y(), 0.0);
  const auto& corner = t.circle(t.largeCornerId());
  EXPECT_DOUBLE_EQ(corner.centre_target.x(), -180.0);
  EXPECT_DOUBLE_EQ(corner.centre_target.y(), 180.0);
  int large = 0, small = 0;
  for (const auto& c : t.circles()) {
    large += c.kind == CircleKind::Large;
    small += c.kind == CircleKind::Small;
  }
  EXPECT_EQ(large, 2);
  EXPECT_EQ(small, 1);
}

TEST(CircleGridTarget, RejectsEvenSizesAndBrokenDiameterRule) {
  CircleGridTargetConfig c;
  c.cols = 6;
  EXPECT_THROW(CircleGridTarget{c}, InputError);
  c = {};
  c.small_diameter_mm = 20;  // 2C >= 4B broken
  EXPECT_THROW(CircleGridTarget{c}, InputError);
  c = {};
  c.pitch_x_mm = 40;  // large circles would touch
  EXPECT_THROW(CircleGridTarget{c}, InputError);
}

}  // namespace
}  // namespace spancal
