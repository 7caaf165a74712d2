// The SVG writer: escaping, numbers, ticks, base64, and that its output is well-formed.
#include <gtest/gtest.h>

#include "calib/report/svg.hpp"
#include "xhtml_check.hpp"

namespace spancal::report {
namespace {

TEST(Svg, EscapesTextAndAttributes) {
  EXPECT_EQ(xmlEscape("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&#39;");
  Svg s(100, 50, "x\"y");
  s.text(10, 10, "<script>&</script>");
  s.rect(0, 0, 10, 10, "#fff\"");
  const testing::XmlDoc doc(s.str());
  ASSERT_TRUE(doc.ok()) << doc.error();
  EXPECT_EQ(doc.strings("//s:text").at(0), "<script>&</script>");
  EXPECT_EQ(doc.strings("/s:svg/@id").at(0), "x\"y");
}

TEST(Svg, TheCheckRejectsBrokenMarkup) {
  EXPECT_FALSE(testing::XmlDoc("<svg><g></svg>").ok());
  EXPECT_FALSE(testing::XmlDoc("<p>a &nbsp; b</p>").ok());  // HTML entity, not XML
  EXPECT_FALSE(testing::XmlDoc("<p a=1/>").ok());
  EXPECT_TRUE(testing::XmlDoc("<p a=\"1\">&#160;</p>").ok());
}

TEST(Svg, NumbersAndTicks) {
  EXPECT_EQ(num(-0.0001, 2), "0.00");
  EXPECT_EQ(num(1.005, 1), "1.0");
  EXPECT_EQ(num(-2.5, 1), "-2.5");
  const auto t = niceTicks(0, 0.0123, 5);
  ASSERT_GE(t.size(), 3u);
  EXPECT_DOUBLE_EQ(t[0], 0);
  EXPECT_NEAR(t[1] - t[0], 0.005, 1e-15);  // 0.0123 / 5 = 0.00246 -> 0.005
  const auto u = niceTicks(-740, 2900, 5);
  EXPECT_NEAR(u[1] - u[0], 1000, 1e-9);
  EXPECT_GE(u.front(), -740);
  EXPECT_LE(u.back(), 2900);
}

TEST(Svg, Base64) {
  EXPECT_EQ(base64({}), "");
  EXPECT_EQ(base64({'M'}), "TQ==");
  EXPECT_EQ(base64({'M', 'a'}), "TWE=");
  EXPECT_EQ(base64({'M', 'a', 'n'}), "TWFu");
  EXPECT_EQ(base64({0xff, 0xfe, 0xfd, 0x00}), "//79AA==");
}

TEST(Svg, AxesMapDataOntoThePlotArea) {
  Svg s(200, 200);
  Axes up(s, 10, 10, 100, 50, {0, 10}, {0, 5});
  EXPECT_NEAR(up.map(0, 0).x(), 10, 1e-12);
  EXPECT_NEAR(up.map(0, 0).y(), 60, 1e-12);  // y up: data 0 at the bottom
  EXPECT_NEAR(up.map(10, 5).y(), 10, 1e-12);
  Axes img(s, 10, 10, 100, 100, {0, 10}, {0, 5}, false, true);  // equal: 10 px per unit
  EXPECT_NEAR(img.scaleX(), 10, 1e-12);
  EXPECT_NEAR(img.map(5, 2.5).x(), 60, 1e-12);
  EXPECT_NEAR(img.map(5, 2.5).y(), 60, 1e-12);
}

}  // namespace
}  // namespace spancal::report
