// Configuration: a valid file loads completely; every kind of defect is an InputError that
// names the file, the line and the key.
#include <gtest/gtest.h>

#include <algorithm>
#include <regex>

#include "calib/core/error.hpp"
#include "daemon/common/config.hpp"
#include "daemon/common/config_checks.hpp"
#include "daemon/common/input_role.hpp"
#include "daemon_fixture.hpp"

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

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(Config, ValidFileLoadsEverything) {
  TempDir dir;
  const DaemonConfig c = parseConfig(spancal::testing::validConfigText(dir), dir.path() / "s.toml");
  ASSERT_EQ(c.cameras.size(), 3u);
  EXPECT_EQ(c.baseCamera().name, "cam1");
  EXPECT_EQ(c.cameras[1].acquisition.selector.value, "S2");
  EXPECT_DOUBLE_EQ(c.cameras[2].intrinsics.fx, 2400);
  EXPECT_EQ(c.cameras[0].intrinsics_file, dir.path() / "cam1.yaml");
  EXPECT_EQ(c.gpio_backend, "pipe");
  ASSERT_EQ(c.gpio.inputs.size(), 2u);
  EXPECT_EQ(c.gpio.inputs[0].line, "3");
  EXPECT_EQ(c.rod.groups.size(), 2u);
  EXPECT_EQ(c.rod.groups[1].cameras, (std::vector<std::string>{"cam2", "cam3"}));
  ASSERT_EQ(c.plan.size(), 4u);
  ASSERT_EQ(c.plan[0].shots.size(), 2u);
  EXPECT_EQ(c.plan[0].shots[1].group, "B");
  EXPECT_DOUBLE_EQ(c.gates.max_rms_px, 0.4);
  EXPECT_EQ(c.control.max_message_bytes, 4096u);
  EXPECT_EQ(c.output.mode, 0640u);
  EXPECT_EQ(c.output.dir, dir.path() / "out");
  EXPECT_EQ(c.sessions.keep, 3);
}

struct Defect {
  const char* what;
  const char* from;
  const char* to;
  const char* expect;  // regex the message must match
};

TEST(Config, EveryDefectNamesFileLineAndKey) {
  const Defect defects[] = {
      {"unknown key", "[gates]\nmax_rms_px = 0.4", "[gates]\nmax_rms_pix = 0.4",
       R"(spancald\.toml:\d+: gates\.max_rms_pix: unknown key 'max_rms_pix')"},
      {"wrong type", "max_message_bytes = 4096", "max_message_bytes = \"big\"",
       R"(spancald\.toml:\d+: control\.max_message_bytes: expected an integer, got a string)"},
      {"missing camera in rod", "cameras = [\"cam2\", \"cam3\"]", "cameras = [\"cam2\", \"cam9\"]",
       R"(spancald\.toml:\d+: method\.rod\.group\[1\]\.cameras\[1\]: unknown camera 'cam9')"},
      {"camera in no group", "cameras = [\"cam2\", \"cam3\"]", "cameras = [\"cam2\"]",
       R"(method\.rod: camera 'cam3' is in no pin group's cameras)"},
      {"unreadable intrinsics", "intrinsics = \"cam2.yaml\"", "intrinsics = \"nope.yaml\"",
       R"(spancald\.toml:\d+: camera\[1\]\.intrinsics: .*nope\.yaml)"},
      {"duplicate camera", "name = \"cam3\"", "name = \"cam2\"",
       R"(camera\[2\]\.name: camera name 'cam2' given twice)"},
      {"same device twice", "serial = \"S3\"", "serial = \"S2\"",
       R"(camera\[2\]: cameras 'cam2' and 'cam3' select the same device)"},
      {"syntax", "[plan]", "[plan", R"(spancald\.toml:\d+:\d+: )"},
      {"bad mode", "mode = \"0640\"", "mode = \"0666\"", R"(output\.mode: world-writable)"},
      {"seated role of no group", "role = \"seated_A\"", "role = \"seated_Z\"",
       R"(input role 'seated_Z' names no pin group 'Z')"},
      {"unknown trigger mode", "mode = \"software\"", "mode = \"sometimes\"",
       R"(spancald\.toml:\d+: trigger\.mode: unknown trigger mode 'sometimes')"},
      {"bad target", "cols = 7", "cols = 6", R"(method\.target: )"},
      {"method L with a rod", "type = \"R\"", "type = \"L\"",
       R"(method\.rod: method L has no rod)"},
      // The method's name is looked up in the method table (calib/core/method.hpp): any other
      // string, control and non-ASCII characters included, is refused with the choices.
      {"unknown method", "type = \"R\"", "type = \"X\"",
       R"(spancald\.toml:\d+: method\.type: expected "R" or "L"$)"},
      {"method in lower case", "type = \"R\"", "type = \"r\"",
       R"(method\.type: expected "R" or "L")"},
      {"method with a control byte", "type = \"R\"", "type = \"R\\u0001\"",
       R"(method\.type: expected "R" or "L")"},
      {"method not ASCII", "type = \"R\"", "type = \"\\u00ff\"",
       R"(method\.type: expected "R" or "L")"},
      {"method not a string", "type = \"R\"", "type = 1", R"(method\.type: expected a string)"},
      // The target and rod reader shared with session.json (calib/io/spec_reader.hpp): the
      // same mistakes, the same words (tests/calib/io/test_session.cpp has the session's side).
      {"offset not finite", "offset_mm = 2340", "offset_mm = nan",
       R"(spancald\.toml:\d+: method\.rod\.group\[1\]\.offset_mm: expected a finite number, got nan)"},
      {"zero direction", "direction_target = [1, 0, 0]", "direction_target = [0, 0, 0]",
       R"(method\.rod\.direction_target: direction must be finite and not zero)"},
      {"duplicate group", "name = \"B\"", "name = \"A\"",
       R"(method\.rod\.group\[1\]\.name: duplicate group 'A')"},
  };
  for (const Defect& d : defects) {
    TempDir dir;
    const std::string text = replaced(spancal::testing::validConfigText(dir), d.from, d.to);
    const std::string msg = errorOf(dir, text);
    EXPECT_TRUE(std::regex_search(msg, std::regex(d.expect))) << d.what << ": " << msg;
  }
}

// Method L: the bar target (1-based point numbers, as in session.json), pairs in turn.
std::string methodLText(const TempDir& dir) { return spancal::testing::methodLConfigText(dir); }

TEST(Config, MethodLLoadsTheBarAndTakesThePairsInTurn) {
  TempDir dir;
  const DaemonConfig c = parseConfig(methodLText(dir), dir.path() / "spancald.toml");
  EXPECT_EQ(c.method, Method::L);
  EXPECT_EQ(c.bar.num_points, 21);
  EXPECT_EQ(c.bar.camera_ranges.at("cam2").first, 11);  // 0-based in code
  EXPECT_EQ(c.bar.camera_ranges.at("cam2").last, 20);
  EXPECT_EQ(c.bar.marker_ids, (std::vector<int>{0, 20}));
  ASSERT_EQ(c.plan.size(), 5u);
  for (std::size_t k = 0; k < c.plan.size(); ++k) {
    ASSERT_EQ(c.plan[k].shots.size(), 1u);
    EXPECT_EQ(c.plan[k].shots[0].group, "");
    EXPECT_EQ(c.plan[k].shots[0].cameras,
              (std::vector<std::string>{"cam1", k % 2 ? "cam3" : "cam2"}));
  }
  EXPECT_EQ(c.gates.min_points_per_view, 6);
}

TEST(Config, MethodLDefectsAreNamed) {
  const Defect defects[] = {
      {"point off the bar", "cam2 = [12, 21]", "cam2 = [12, 22]",
       R"(method\.target\.camera_ranges\.cam2\[1\]: point 22 is not on the bar)"},
      {"unknown camera in a range", "cam3 = [12, 21]", "cam9 = [12, 21]",
       R"(method\.target\.camera_ranges\.cam9: unknown camera 'cam9')"},
      {"grid key in a bar", "spacing_mm = 15.84", "pitch_x_mm = 15.84",
       R"(method\.target\.pitch_x_mm: unknown key)"},
      {"groups in an L plan", "placements = 5", "[[plan.placement]]\ngroups = [\"A\"]",
       R"(plan\.placement\[0\]\.groups: method L has no pin groups)"},
      {"a placement seen by one camera", "placements = 5",
       "[[plan.placement]]\ncameras = [\"cam1\"]",
       R"(plan\.placement\[0\]\.cameras: the bar must be seen by at least 2 cameras)"},
      {"camera in no placement", "placements = 5",
       "[[plan.placement]]\ncameras = [\"cam1\", \"cam2\"]",
       R"(plan: camera 'cam3' is in no placement of the plan)"},
  };
  for (const Defect& d : defects) {
    TempDir dir;
    const std::string msg = errorOf(dir, replaced(methodLText(dir), d.from, d.to));
    EXPECT_TRUE(std::regex_search(msg, std::regex(d.expect))) << d.what << ": " << msg;
  }
}

// [guidance]: the limits are read, the service's defaults hold without the section, and each
// defect names file, line and key.
TEST(Config, GuidanceSectionLoadsAndItsDefectsAreNamed) {
  TempDir dir;
  const std::string text = spancal::testing::validConfigText(dir);
  const DaemonConfig d = parseConfig(text, dir.path() / "spancald.toml");
  EXPECT_TRUE(d.guidance.enabled);
  EXPECT_DOUBLE_EQ(d.guidance.limits.min_image_shift_px, 10);
  EXPECT_EQ(d.guidance.limits.min_points, d.gates.min_points_per_view);
  const std::string with = replaced(text, "[sessions]\n",
                                    "[guidance]\nmin_image_shift_px = 4\nmax_edge_sigma_px = 2.5\n"
                                    "warn_only = [\"blurred\"]\n[sessions]\n");
  const DaemonConfig g = parseConfig(with, dir.path() / "spancald.toml");
  EXPECT_DOUBLE_EQ(g.guidance.limits.min_image_shift_px, 4);
  EXPECT_DOUBLE_EQ(g.guidance.limits.max_edge_sigma_px, 2.5);
  ASSERT_EQ(g.guidance.warn_only.size(), 1u);
  EXPECT_EQ(g.guidance.warn_only[0], guidance::FindingKind::Blurred);
  const std::pair<const char*, const char*> defects[] = {
      {"min_image_shift_px = -1",
       R"(spancald\.toml:\d+: guidance\.min_image_shift_px: must be > 0)"},
      {"warn_only = [\"too_far\"]",
       R"(spancald\.toml:\d+: guidance\.warn_only\[0\]: 'too_far' is not a guidance finding)"},
      {"min_shift = 3", R"(spancald\.toml:\d+: guidance\.min_shift: unknown key)"},
      {"max_obliquity_deg = 95", R"(guidance\.max_obliquity_deg: must be below 90)"}};
  for (const auto& [line, expect] : defects) {
    const std::string msg = errorOf(
        dir, replaced(text, "[sessions]\n", "[guidance]\n" + std::string(line) + "\n[sessions]\n"));
    EXPECT_TRUE(std::regex_search(msg, std::regex(expect))) << line << " -> " << msg;
  }
}

TEST(Config, LineNumberIsTheLineOfTheKey) {
  TempDir dir;
  std::string text = spancal::testing::validConfigText(dir);
  text = replaced(text, "[sessions]\n", "[sessions]\nkeeep = 4\n");
  int line = 1;
  for (char ch : text.substr(0, text.find("keeep"))) line += ch == '\n';
  const std::string msg = errorOf(dir, text);
  EXPECT_NE(msg.find("spancald.toml:" + std::to_string(line) + ": sessions.keeep"),
            std::string::npos)
      << msg;
}

TEST(Config, MissingSectionIsNamed) {
  TempDir dir;
  std::string text = spancal::testing::validConfigText(dir);
  text = replaced(text, "[plan]\nplacements = 4\n", "");
  EXPECT_NE(errorOf(dir, text).find("(top level): missing required key 'plan'"), std::string::npos)
      << errorOf(dir, text);
}

TEST(Config, ExampleFileInDocsLoads) {
  // docs/examples/spancald.toml loads in place, as installed (cam1..3.yaml beside it); the
  // groups it names may be missing here: those are refused by checkEnvironment, not the loader.
  const std::filesystem::path file = SPANCAL_SOURCE_DIR "/docs/examples/spancald.toml";
  const DaemonConfig c = loadConfig(file);
  ASSERT_EQ(c.cameras.size(), 3u);
  EXPECT_EQ(c.cameras[0].intrinsics_file, file.parent_path() / "cam1.yaml");
  EXPECT_EQ(c.cameras[0].intrinsics.width, 1280);
  EXPECT_FALSE(c.plan.empty());
  // Headless: the panel starts a calibration and a check; no terminal is needed.
  for (const char* role : {"start", "check", "foot_switch"})
    EXPECT_TRUE(std::any_of(c.gpio.inputs.begin(), c.gpio.inputs.end(),
                            [&](const auto& input) { return input.role == role; }))
        << "the example has no GPIO input with role " << role;
}

// Users and groups this system lacks: all of them named at once (file, line, key), by the
// check the start and --check share, not one per run by the loader.
TEST(Config, EveryMissingAccountIsNamedAtOnce) {
  TempDir dir;
  std::string text = spancal::testing::validConfigText(dir);
  text = replaced(text, "[control]\n",
                  "[control]\nallowed_users = [\"spancal-absent-user\"]\n"
                  "allowed_groups = [\"spancal-absent-a\", \"spancal-absent-b\"]\n");
  const DaemonConfig c = parseConfig(text, dir.path() / "spancald.toml");
  const std::vector<std::string> p = checkEnvironment(c);
  for (const char* want : {"control.allowed_users[0]: no user named 'spancal-absent-user'",
                           "control.allowed_groups[0]: no group named 'spancal-absent-a'",
                           "control.allowed_groups[1]: no group named 'spancal-absent-b'"})
    EXPECT_TRUE(std::any_of(p.begin(), p.end(), [&](const std::string& x) {
      return x.find(want) != std::string::npos && x.find("spancald.toml:") != std::string::npos;
    })) << want;
  EXPECT_TRUE(c.control.allowed_gids.empty()) << "no id is made up for a missing group";
}

// Roles are read once into a kind; a seated contact carries its group; near misses are unknown.
TEST(InputRole, SpellingsMapToKindsAndNearMissesAreUnknown) {
  using K = InputRole::Kind;
  EXPECT_EQ(parseInputRole("start")->kind, K::Start);
  EXPECT_EQ(parseInputRole("abort")->kind, K::Abort);
  EXPECT_EQ(parseInputRole("retry")->kind, K::Retry);
  EXPECT_EQ(parseInputRole("foot_switch")->kind, K::Confirm);
  EXPECT_TRUE(parseInputRole("confirm")->confirms());
  const auto seated = parseInputRole("seated_B2");
  ASSERT_TRUE(seated.has_value());
  EXPECT_EQ(seated->kind, K::Seated);
  EXPECT_EQ(seated->group, "B2");
  EXPECT_TRUE(seated->confirms());
  for (const char* bad : {"seated_", "Start", "foot switch", "", "lamp_good", "seated"})
    EXPECT_FALSE(parseInputRole(bad).has_value()) << bad;
}

}  // namespace
}  // namespace spancal::daemon

namespace spancal::daemon {
namespace {

// [check] (docs/check.md): defaults without the section, values read, each defect named; the
// GPIO "check" input role is known; method L's check plan takes each camera pair's first.
TEST(Config, CheckSectionLoadsAndItsDefectsAreNamed) {
  TempDir dir;
  const std::string text = spancal::testing::validConfigText(dir);
  const DaemonConfig d = parseConfig(text, dir.path() / "spancald.toml");
  EXPECT_DOUBLE_EQ(d.check.false_alarm, CheckConfig{}.false_alarm);
  EXPECT_EQ(d.check.placements, 1);
  EXPECT_EQ(checkPlan(d).size(), 1u);
  const DaemonConfig c = parseConfig(
      replaced(text, "[sessions]\n",
               "[check]\nfalse_alarm = 0.002\nmin_points = 20\nplacements = 2\n[sessions]\n"),
      dir.path() / "spancald.toml");
  EXPECT_DOUBLE_EQ(c.check.false_alarm, 0.002);
  EXPECT_EQ(c.check.min_points, 20);
  ASSERT_EQ(checkPlan(c).size(), 2u);
  EXPECT_EQ(checkPlan(c)[1].shots.size(), c.plan[1].shots.size());
  const std::pair<const char*, const char*> defects[] = {
      {"false_alarm = 0", R"(spancald\.toml:\d+: check\.false_alarm: must lie between 0 and 1)"},
      {"false_alarm = 1.5", R"(check\.false_alarm: must lie between 0 and 1)"},
      {"placements = 99", R"(check\.placements: must be between 1 and the plan's \d+)"},
      {"placements = 0", R"(check\.placements: must be between 1)"},
      {"min_points = -3", R"(check\.min_points: must be between 1 and 100000)"},
      {"threshold = 3", R"(check\.threshold: unknown key)"}};
  for (const auto& [line, expect] : defects) {
    const std::string msg = errorOf(
        dir, replaced(text, "[sessions]\n", "[check]\n" + std::string(line) + "\n[sessions]\n"));
    EXPECT_TRUE(std::regex_search(msg, std::regex(expect))) << line << " -> " << msg;
  }
  // Method L: the first placements of each camera pair the plan places the bar for (the plan
  // alternates cam1-cam2 and cam1-cam3).
  const DaemonConfig l = parseConfig(methodLText(dir), dir.path() / "spancald.toml");
  ASSERT_EQ(checkPlan(l).size(), 2u);
  EXPECT_EQ(checkPlan(l)[0].shots[0].cameras, (std::vector<std::string>{"cam1", "cam2"}));
  EXPECT_EQ(checkPlan(l)[1].shots[0].cameras, (std::vector<std::string>{"cam1", "cam3"}));
  EXPECT_EQ(l.check.min_bar_points, 6);
  const DaemonConfig l2 =
      parseConfig(replaced(methodLText(dir), "[sessions]\n",
                           "[check]\nplacements = 2\nmin_bar_points = 8\n[sessions]\n"),
                  dir.path() / "spancald.toml");
  EXPECT_EQ(checkPlan(l2).size(), 4u);
  EXPECT_EQ(l2.check.min_bar_points, 8);
  const std::string msg = errorOf(
      dir, replaced(methodLText(dir), "[sessions]\n", "[check]\nmin_bar_points = 2\n[sessions]\n"));
  EXPECT_TRUE(std::regex_search(msg, std::regex(R"(check\.min_bar_points: must be between 3)")))
      << msg;
}

}  // namespace
}  // namespace spancal::daemon
