// The bar of discs of method L (calib/target/bar_target.hpp): positions, markers, camera ranges,
// and the refusals of a malformed bar, each naming the value.
#include "calib/target/bar_target.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "calib/core/error.hpp"

namespace spancal {
namespace {

// The refusal of `c`, or a failure when it is accepted.
std::string refusal(BarTargetConfig c) {
  try {
    BarTarget bar(std::move(c));
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted";
  return {};
}

TEST(BarTarget, ThePapersBar) {
  const BarTarget bar(paperBarConfig());
  EXPECT_EQ(bar.size(), 21);
  EXPECT_DOUBLE_EQ(bar.length(), 20 * 15.84);
  EXPECT_DOUBLE_EQ(bar.position(0), 0.0);
  EXPECT_DOUBLE_EQ(bar.position(7), 7 * 15.84);
  EXPECT_TRUE(bar.isMarker(0));
  EXPECT_TRUE(bar.isMarker(20));
  EXPECT_FALSE(bar.isMarker(10));
  EXPECT_DOUBLE_EQ(bar.diameter(0), 9.0);
  EXPECT_DOUBLE_EQ(bar.diameter(10), 6.0);
  ASSERT_TRUE(bar.rangeOf("cam2").has_value());
  EXPECT_EQ(bar.rangeOf("cam2")->first, 11);
  EXPECT_EQ(bar.rangeOf("cam2")->size(), 10);
  EXPECT_FALSE(bar.rangeOf("cam3").has_value());
}

TEST(BarTarget, MarkersAreSortedAndLookedUpInAnyOrder) {
  BarTargetConfig c;
  c.marker_ids = {20, 5, 0};
  const BarTarget bar(c);
  EXPECT_TRUE(bar.isMarker(5));
  EXPECT_FALSE(bar.isMarker(6));
}

TEST(BarTarget, MalformedBarsAreRefusedNamingTheValue) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  BarTargetConfig c;
  c.num_points = 2;
  EXPECT_NE(refusal(c).find("at least 3 points (num_points = 2)"), std::string::npos);
  c = {};
  c.spacing_mm = nan;
  EXPECT_NE(refusal(c).find("spacing_mm must be positive"), std::string::npos);
  c = {};
  c.spacing_mm = -15.84;
  EXPECT_NE(refusal(c).find("spacing_mm must be positive"), std::string::npos);
  c = {};
  c.diameter_mm = nan;
  EXPECT_NE(refusal(c).find("diameter_mm must be positive and below the spacing"),
            std::string::npos);
  c = {};
  c.diameter_mm = 16;  // discs overlapping their neighbours
  EXPECT_NE(refusal(c).find("diameter_mm"), std::string::npos);
  c = {};
  c.marker_diameter_mm = 6.5;  // markers not told apart by their area
  EXPECT_NE(refusal(c).find("more than 20%"), std::string::npos);
  c = {};
  c.marker_ids = {0, 21};
  EXPECT_NE(refusal(c).find("marker point 22 is not on the bar (points 1..21)"), std::string::npos);
  c = {};
  c.marker_ids = {3, 3};
  EXPECT_NE(refusal(c).find("marker point 4 listed twice"), std::string::npos);
  c = {};
  c.camera_ranges["cam1"] = {18, 21};
  EXPECT_NE(refusal(c).find("camera cam1: range of points 19..22 must lie in 1..21"),
            std::string::npos);
  c = {};
  c.camera_ranges["cam1"] = {4, 5};
  EXPECT_NE(refusal(c).find("hold at least 3 points"), std::string::npos);
}

}  // namespace
}  // namespace spancal
