// The model-fit gate of method L (calib/line/line_gate.hpp) on rendered sessions with rigs and
// placements unlike the project's default L session (calib/sim/line_mistakes.hpp: three cameras
// of two image sizes around a 17-point bar of 20 mm spacing; two cameras 0.6 m apart converging on
// a 25-point bar of 14 mm, its normal circles imaged ~10 px), no camera ranges: every input
// mistake of issue 24 is refused and named right, and the correct session passes. As
// test_rod_gate_rigs.cpp does for method R.
#include <gtest/gtest.h>

#include <cstdlib>

#include "calib/pipeline/line_pipeline.hpp"
#include "calib/sim/line_mistakes.hpp"
#include "support/suite_dir.hpp"

namespace spancal {
namespace {

// The rigs at seed 24 (the placements and the images' noise).
const std::vector<LineMistakeRig>& rigs() {
  static const std::vector<LineMistakeRig> r = unlikeLineRigs(24);
  return r;
}

class LineGateRigTest : public testing::SuiteDirTest<LineGateRigTest, int> {
 protected:
  static const LineMistakeRig& rig() { return rigs().at(static_cast<size_t>(GetParam())); }
  // The rig rendered once per suite, the mistake made on a copy.
  static Session session(LineMistake m) {
    return writeLineMistakeSession(suiteDir() / rig().name, std::to_string(static_cast<int>(m)),
                                   rig(), m);
  }
  static LineGate solve(const Session& s, const char* what) {
    LinePipelineOptions o;
    o.leave_one_out = false;
    const LineGate g = solveLineSession(s, o).gate;
    std::printf("%s, %s: %s (sigma0 %.4f px, predicted %.4f px, sizes %+.2f %%)\n%s\n",
                rig().name.c_str(), what, g.pass ? "passed" : "refused", g.sigma0_px,
                g.predicted_sigma_px, 100 * g.size_error, g.message().c_str());
    return g;
  }
  static LineGate gate(LineMistake m) { return solve(session(m), lineMistakeName(m)); }
  static void namedRight(LineMistake m, const LineGate& g) {
    std::string why;
    EXPECT_TRUE(lineGateNamedRight(rig(), m, g, &why)) << why << "\n" << g.message();
  }
};

TEST_P(LineGateRigTest, CorrectSessionPasses) {
  const LineGate g = gate(LineMistake::None);
  EXPECT_TRUE(g.pass) << g.message();
  EXPECT_LT(std::abs(g.size_error), 0.006);
}

TEST_P(LineGateRigTest, SpacingTypedWrongWithTheDiametersRightIsNamedTheSpacing) {
  const LineGate g = gate(LineMistake::Spacing);
  namedRight(LineMistake::Spacing, g);  // the study's criterion (line_mistakes.hpp)
  ASSERT_FALSE(g.pass);
  // The images cannot tell a spacing from both diameters off by the same factor: said plainly.
  EXPECT_NE(g.findings.front().detail.find("cannot tell the two apart"), std::string::npos)
      << g.message();
  // The spacing that fits is the true one, within the sizes' bias on correct sessions (≤ 0.4 %,
  // docs/accuracy.md).
  const std::string& d = g.findings.front().detail;
  const size_t at = d.find("a spacing of ");
  ASSERT_NE(at, std::string::npos) << g.message();
  const double truth = rig().config.target.spacing_mm;
  EXPECT_NEAR(std::atof(d.c_str() + at + 13), truth, 0.006 * truth) << g.message();
}

TEST_P(LineGateRigTest, MarkerDiameterTypedWrongIsNamedTheMarkerDiameterWhereBothKindsAreMeasured) {
  // Only one kind of circle off: not the spacing (that scales both kinds alike). On wide-pair
  // the normal circles are imaged ~10 px, under LineGateOptions::min_size_px: only the markers
  // are measured, and the gate says it cannot tell their diameter from the spacing.
  Session s = session(LineMistake::None);
  s.bar.marker_diameter_mm *= 1.04;
  saveSession(s);
  const LineGate g = solve(loadSession(s.dir), "marker diameter 4 % large");
  ASSERT_FALSE(g.pass);
  if (rig().name == "three-cameras") {
    EXPECT_EQ(g.findings.front().what, "bar marker diameter") << g.message();
  } else {
    EXPECT_EQ(g.findings.front().what, "bar spacing") << g.message();
    EXPECT_NE(g.findings.front().detail.find("only the marker circles are imaged large enough"),
              std::string::npos)
        << g.message();
  }
}

TEST_P(LineGateRigTest, SwappedIntrinsicsFilesAreNamedAsSwapped) {
  const LineGate g = gate(LineMistake::SwappedIntrinsics);
  namedRight(LineMistake::SwappedIntrinsics, g);
  ASSERT_FALSE(g.pass);
  EXPECT_NE(g.findings.front().detail.find("the misfit sits"), std::string::npos) << g.message();
}

TEST_P(LineGateRigTest, ImagesSwappedWithinAPlacementAreNamedWithThePlacement) {
  const LineGate g = gate(LineMistake::SwappedImages);
  namedRight(LineMistake::SwappedImages, g);
  ASSERT_FALSE(g.pass);
}

TEST_P(LineGateRigTest, FocalLengthTwoPercentOffIsNamedTheCamerasFocalLength) {
  const LineGate g = gate(LineMistake::FocalLength);
  namedRight(LineMistake::FocalLength, g);
  ASSERT_FALSE(g.pass);
  // Freed, the focal length comes back to the truth: −1.96 % of the given.
  EXPECT_NE(g.findings.front().detail.find("a focal length -1.9"), std::string::npos)
      << g.message();
}

INSTANTIATE_TEST_SUITE_P(UnlikeTheDefault, LineGateRigTest, ::testing::Values(0, 1),
                         [](const ::testing::TestParamInfo<int>& p) {
                           return p.param == 0 ? "ThreeCameras" : "WidePair";
                         });

}  // namespace
}  // namespace spancal
