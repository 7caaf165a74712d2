// spancald.toml's [tolerances] (docs/daemon.md): the keys, ranges and messages of
// session.json's "tolerances" (one reader, calib/io/spec_reader.hpp; the session's side is
// tests/calib/io/test_session_tolerances.cpp), each mistake named with file, line and key; the
// stated tolerances and an intrinsics file's covariance carried into the recorded session that
// the daemon solves.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "calib/core/error.hpp"
#include "calib/io/intrinsics_file.hpp"
#include "daemon/common/config.hpp"
#include "daemon/common/config_checks.hpp"
#include "daemon/spancald/session_recorder.hpp"
#include "daemon_fixture.hpp"
#include "support/tolerance_cases.hpp"

namespace spancal::daemon {
namespace {

using spancal::testing::TempDir;

std::string errorOf(const TempDir& dir, const std::string& text) {
  try {
    parseConfig(text, dir.path() / "spancald.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

int lineOf(const std::string& text, const std::string& what) {
  int line = 1;
  for (char ch : text.substr(0, text.find(what))) line += ch == '\n';
  return line;
}

TEST(ConfigTolerances, EveryKeyIsReadAsInSessionJson) {
  TempDir dir;
  const std::string text =
      spancal::testing::validConfigText(dir) + "\n" + spancal::testing::kFullTolerancesToml;
  const DaemonConfig c = parseConfig(text, dir.path() / "spancald.toml");
  spancal::testing::expectFullTolerances(c.tolerances);
}

TEST(ConfigTolerances, AbsentMeansExactAndSaysSo) {
  TempDir dir;
  const DaemonConfig c =
      parseConfig(spancal::testing::validConfigText(dir), dir.path() / "spancald.toml");
  EXPECT_FALSE(c.tolerances.given);
  const auto notes = describeInputUncertainty(c);
  ASSERT_EQ(notes.size(), 5u);  // three cameras, rod, plate
  for (const auto& n : notes) EXPECT_TRUE(n.exact) << n.text;
  EXPECT_NE(notes[1].text.find("camera cam2: intrinsics taken as exact (cam2.yaml has no "
                               "covariance, [tolerances] no intrinsics_sigma)"),
            std::string::npos)
      << notes[1].text;
}

TEST(ConfigTolerances, EveryMistakeNamesFileLineAndKey) {
  for (const auto& c : spancal::testing::toleranceMistakes()) {
    TempDir dir;
    const std::string base = c.method == Method::R ? spancal::testing::validConfigText(dir)
                                                   : spancal::testing::methodLConfigText(dir);
    const std::string text = base + "\n[tolerances]\n" + c.toml + "\n";
    const std::string msg = errorOf(dir, text);
    const std::string where =
        (dir.path() / "spancald.toml").string() + ":" + std::to_string(lineOf(text, c.toml));
    EXPECT_NE(msg.find(where + ": " + c.expect), std::string::npos) << c.what << ": " << msg;
  }
}

// TOML's own non-numbers and a misplaced table: refused at the line, naming the key.
TEST(ConfigTolerances, NanInfAndWrongShapesAreRefused) {
  const std::pair<const char*, const char*> cases[] = {
      {"temperature_sigma_k = nan",
       "tolerances.temperature_sigma_k: expected a finite number, got nan"},
      {"rod_offset_sigma_mm = inf",
       "tolerances.rod_offset_sigma_mm: expected a finite number, got inf"},
      {"intrinsics_sigma = { fx = -nan }",
       "tolerances.intrinsics_sigma.fx: expected a finite number"},
      {"intrinsics_sigma = 0.3", "tolerances.intrinsics_sigma: expected a table, got a number"},
      {"plate_scale_sigma = 1e999", "spancald.toml:"},
  };
  for (const auto& [line, expect] : cases) {
    TempDir dir;
    const std::string text =
        spancal::testing::validConfigText(dir) + "\n[tolerances]\n" + line + "\n";
    const std::string msg = errorOf(dir, text);
    EXPECT_NE(msg.find(expect), std::string::npos) << line << " -> " << msg;
    EXPECT_NE(msg.find("spancald.toml:" + std::to_string(lineOf(text, line))), std::string::npos)
        << line << " -> " << msg;
  }
  TempDir dir;
  const std::string twice = spancal::testing::validConfigText(dir) +
                            "\n[tolerances]\nplate_scale_sigma = 1e-4\n[tolerances]\n";
  EXPECT_NE(errorOf(dir, twice).find("spancald.toml:"), std::string::npos) << errorOf(dir, twice);
}

// The guidance asks for the turn about the rod only where it matters: method R with some
// camera's intrinsics refined; the limit is a [guidance] key.
TEST(ConfigTolerances, RollAboutTheRodIsAskedForWhileIntrinsicsAreRefined) {
  TempDir dir;
  const std::string r = spancal::testing::validConfigText(dir);
  const std::string sigma = "\n[tolerances]\nintrinsics_sigma = { fx = 0.3 }\n";
  auto parse = [&](const std::string& text) {
    return parseConfig(text, dir.path() / "spancald.toml");
  };
  EXPECT_FALSE(parse(r).guidance.limits.roll_axis_target.has_value());
  const DaemonConfig refined = parse(r + sigma);
  ASSERT_TRUE(refined.guidance.limits.roll_axis_target.has_value());
  EXPECT_TRUE(refined.guidance.limits.roll_axis_target->isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_DOUBLE_EQ(refined.guidance.limits.min_roll_spread_deg, 30);
  EXPECT_FALSE(refined.guidance.limits.bar_turn_rule);
  const DaemonConfig line = parse(spancal::testing::methodLConfigText(dir) + sigma);
  EXPECT_FALSE(line.guidance.limits.roll_axis_target.has_value());
  EXPECT_TRUE(line.guidance.limits.bar_turn_rule);
  EXPECT_DOUBLE_EQ(line.guidance.limits.min_bar_turn_spread_deg, 35);
  EXPECT_FALSE(parse(spancal::testing::methodLConfigText(dir)).guidance.limits.bar_turn_rule);
  // A file's covariance alone is enough.
  IntrinsicsCovariance cov = IntrinsicsCovariance::Zero();
  cov(0, 0) = 0.09;
  saveIntrinsics(dir.path() / "cam3.yaml", spancal::testing::testIntrinsics(), cov);
  EXPECT_TRUE(parse(r).guidance.limits.roll_axis_target.has_value());
  const std::string with = r + "\n[guidance]\nmin_roll_spread_deg = 40\n";
  EXPECT_DOUBLE_EQ(parse(with).guidance.limits.min_roll_spread_deg, 40);
  const std::string bad = r + "\n[guidance]\nmin_roll_spread_deg = 400\n";
  EXPECT_NE(errorOf(dir, bad).find(":" + std::to_string(lineOf(bad, "min_roll_spread_deg")) +
                                   ": guidance.min_roll_spread_deg: must be at most 180"),
            std::string::npos)
      << errorOf(dir, bad);
}

// The daemon's loading path keeps an intrinsics file's covariance, and the recorder writes it
// and [tolerances] into the session the solver is given (SessionRecorder::write) and into the
// folder `spancal solve` re-solves.
TEST(ConfigTolerances, CovarianceAndTolerancesReachTheRecordedSession) {
  TempDir dir;
  std::string text = spancal::testing::validConfigText(dir);
  IntrinsicsCovariance cov = IntrinsicsCovariance::Zero();
  const double sigma[10] = {0.4, 0.4, 0.3, 0.3, 0, 0.002, 0, 0.0003, 0.0003, 0};
  for (int i = 0; i < 10; ++i) cov(i, i) = sigma[i] * sigma[i];
  cov(0, 1) = cov(1, 0) = 0.5 * 0.4 * 0.4;  // fx, fy correlated
  saveIntrinsics(dir.path() / "cam2.yaml", spancal::testing::testIntrinsics(), cov);
  text += "\n";
  text += spancal::testing::kFullTolerancesToml;
  const DaemonConfig c = parseConfig(text, dir.path() / "spancald.toml");
  ASSERT_TRUE(c.cameras[1].intrinsics_covariance.has_value());
  EXPECT_FALSE(c.cameras[0].intrinsics_covariance.has_value());
  EXPECT_TRUE(c.cameras[1].intrinsics_covariance->isApprox(cov, 1e-9));

  const auto notes = describeInputUncertainty(c);
  EXPECT_NE(notes[0].text.find("camera cam1: intrinsics refined, 1σ from [tolerances] "
                               "intrinsics_sigma (fx 0.3 fy 0.3 cx 0.25 cy 0.25 k1 0.001 p1 "
                               "0.0002 p2 0.0002)"),
            std::string::npos)
      << notes[0].text;
  EXPECT_NE(notes[1].text.find("camera cam2: intrinsics refined, 1σ from cam2.yaml's covariance"),
            std::string::npos)
      << notes[1].text;
  for (const auto& n : notes) EXPECT_FALSE(n.exact) << n.text;

  SessionRecorder rec(c, "20261215T100000Z");
  const cv::Mat blank(1026, 1282, CV_8UC1, cv::Scalar(0));
  rec.keep(0, 0, "A", "cam1", blank, {});
  rec.keep(0, 1, "B", "cam2", blank, {});
  rec.keep(0, 1, "B", "cam3", blank, {});
  const Session given = rec.write();
  const Session reread = loadSession(rec.dir());
  for (const Session* s : {&given, &reread}) {
    spancal::testing::expectFullTolerances(s->tolerances);
    ASSERT_TRUE(s->cameras[1].intrinsics_covariance.has_value());
    EXPECT_TRUE(s->cameras[1].intrinsics_covariance->isApprox(cov, 1e-9));
    EXPECT_FALSE(s->cameras[0].intrinsics_covariance.has_value());
  }
}

}  // namespace
}  // namespace spancal::daemon
