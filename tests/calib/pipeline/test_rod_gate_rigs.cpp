// The model-fit gate of method R (calib/rod/rod_gate.hpp) on rendered sessions with rigs and
// placements unlike the project's default (calib/sim/rod_mistakes.hpp: three cameras of two
// image sizes at three pin groups and a 9×7 plate of 40 mm pitch, rolls of one sign; two cameras
// with the rod along the plate's Y axis, rolls −40…+18°): every input mistake of issue 24 is
// refused and named right, and the correct session passes.
#include <gtest/gtest.h>

#include <map>

#include "calib/pipeline/rod_pipeline.hpp"
#include "calib/sim/rod_mistakes.hpp"
#include "support/suite_dir.hpp"

namespace spancal {
namespace {

class RodGateRigTest : public testing::SuiteDirTest<RodGateRigTest, int> {
 protected:
  static const RodMistakeRig& rig() {
    static const std::vector<RodMistakeRig> rigs = unlikeRodRigs(24);
    return rigs.at(static_cast<size_t>(GetParam()));
  }
  // The rig rendered once per suite (small images: a few seconds), the mistake made on a copy.
  static Session session(RodMistake m) {
    RenderOptions ro;
    ro.seed = 24;
    ro.blur_sigma_px = 0.8;
    ro.noise_sigma = 2.0;
    ro.supersample = 8;
    return writeRodMistakeSession(suiteDir() / rig().name, std::to_string(static_cast<int>(m)),
                                  rig(), m, ro);
  }
  static RodPipelineResult solve(const Session& s) {
    RodPipelineOptions o;
    o.leave_one_out = false;
    return solveRodSession(s, o);
  }
  static RodGate gate(RodMistake m) { return print(rodMistakeName(m), solve(session(m)).gate); }
  static RodGate print(const char* what, const RodGate& g) {
    std::printf("%s, %s: %s (sigma0 %.4f px, predicted %.4f px)\n%s\n", rig().name.c_str(), what,
                g.pass ? "passed" : "refused", g.sigma0_px, g.predicted_sigma_px,
                g.message().c_str());
    return g;
  }
  static bool anyNames(const RodGate& g, const std::string& what) {
    for (const auto& f : g.findings)
      if (f.what.find(what) != std::string::npos) return true;
    return false;
  }
  static bool rodMistakeNamedRight(RodMistake m, const RodGate& g) {
    std::string why;
    const bool ok = rodGateNamedRight(rig(), m, g, &why);
    EXPECT_TRUE(ok) << why;
    return ok;
  }
};

TEST_P(RodGateRigTest, CorrectSessionPasses) {
  const RodGate g = gate(RodMistake::None);
  rodMistakeNamedRight(RodMistake::None, g);  // the study's criterion (rod_mistakes.hpp)
  EXPECT_TRUE(g.pass) << g.message();
  for (const auto& c : g.cameras) EXPECT_LT(std::abs(c.size_error), 0.002) << c.camera;
}

TEST_P(RodGateRigTest, PitchTypedWrongWithTheDiametersRightIsNamedThePitch) {
  const RodGate g = gate(RodMistake::Pitch);
  rodMistakeNamedRight(RodMistake::Pitch, g);  // the study's criterion (rod_mistakes.hpp)
  ASSERT_FALSE(g.pass);
  EXPECT_EQ(g.findings.front().what, "target pitch") << g.message();
  // Never advice that breaks a correct rod.
  EXPECT_FALSE(anyNames(g, "rod group")) << g.message();
}

TEST_P(RodGateRigTest, PitchWhoseResidualMisfitIsUnderTheLimitIsNamedByTheSizes) {
  // Some placements hide most of a pitch error in the residuals (2.2× on some seeds of
  // study_rod_mistakes): the gate refuses on the sizes, and its diagnosis must still tell the
  // pitch from the diameters. Here with the residual limit raised over this session's misfit.
  const RodPipelineResult r = solve(session(RodMistake::Pitch));
  RodGateOptions o;
  o.max_chi2_ratio = 50;
  const RodGate g = print("pitch, residual limit 50×", checkRodModelFit(r.input, r.joint, o));
  ASSERT_FALSE(g.pass);
  EXPECT_EQ(g.findings.front().what, "target pitch") << g.message();
  EXPECT_FALSE(anyNames(g, "rod group")) << g.message();
}

TEST_P(RodGateRigTest, DiametersTypedWrongWithThePitchRightAreNamedTheDiameters) {
  Session s = session(RodMistake::None);
  s.grid.large_diameter_mm *= 1.03, s.grid.normal_diameter_mm *= 1.03;
  s.grid.small_diameter_mm *= 1.03;
  saveSession(s);
  const RodGate g = print("diameters 3 % large", solve(loadSession(s.dir)).gate);
  ASSERT_FALSE(g.pass);
  EXPECT_EQ(g.findings.front().what, "target circle diameters") << g.message();
  EXPECT_FALSE(anyNames(g, "rod group")) << g.message();
}

TEST_P(RodGateRigTest, SwappedIntrinsicsFilesAreNamedAsSwapped) {
  const RodGate g = gate(RodMistake::SwappedIntrinsics);
  rodMistakeNamedRight(RodMistake::SwappedIntrinsics,
                       g);  // the study's criterion (rod_mistakes.hpp)
  ASSERT_FALSE(g.pass);
  EXPECT_EQ(g.findings.front().what,
            "intrinsics files of cameras " + rig().swap.first + " and " + rig().swap.second)
      << g.message();
}

TEST_P(RodGateRigTest, ImagesSwappedWithinAPlacementAreNamedWithThePlacement) {
  const RodGate g = gate(RodMistake::SwappedImages);
  rodMistakeNamedRight(RodMistake::SwappedImages, g);  // the study's criterion (rod_mistakes.hpp)
  ASSERT_FALSE(g.pass);
  EXPECT_EQ(g.findings.front().what, "images of cameras " + rig().swap.first + " and " +
                                         rig().swap.second + " in placement " +
                                         std::to_string(rig().swap_placement + 1))
      << g.message();
}

TEST_P(RodGateRigTest, FocalLengthTwoPercentOffIsNamedTheCamerasFocalLength) {
  const RodGate g = gate(RodMistake::FocalLength);
  rodMistakeNamedRight(RodMistake::FocalLength, g);  // the study's criterion (rod_mistakes.hpp)
  ASSERT_FALSE(g.pass);
  EXPECT_EQ(g.findings.front().what, "camera " + rig().focal_camera) << g.message();
  EXPECT_NE(g.findings.front().detail.find("focal length"), std::string::npos) << g.message();
  EXPECT_FALSE(anyNames(g, "rod group")) << g.message();
}

TEST_P(RodGateRigTest, RodOffsetTypoIsNamedTheGroup) {
  const RodGate g = gate(RodMistake::RodOffset);
  rodMistakeNamedRight(RodMistake::RodOffset, g);  // the study's criterion (rod_mistakes.hpp)
  ASSERT_FALSE(g.pass);
  const std::string group = "rod group " + std::to_string(rig().typo_group) + " offset";
  EXPECT_EQ(g.findings.front().what, group) << g.message();
  // With two groups a plate of another size (pitch and diameters together) scales the scene as
  // the offset does: both must be said. With three, only the one group fits.
  const bool both = g.findings.front().detail.find("as well with target") != std::string::npos;
  EXPECT_EQ(both, rig().spec.group_offsets_mm.size() == 2) << g.message();
}

INSTANTIATE_TEST_SUITE_P(UnlikeTheDefault, RodGateRigTest, ::testing::Values(0, 1),
                         [](const ::testing::TestParamInfo<int>& p) {
                           return p.param == 0 ? "ThreeCameras" : "RodAlongY";
                         });

}  // namespace
}  // namespace spancal
