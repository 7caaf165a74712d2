// session.json's "tolerances" (docs/session-format.md): read by the reader spancald.toml's
// [tolerances] shares (calib/io/spec_reader.hpp); every mistake of tests/support/
// tolerance_cases.hpp refused with the file and the key, as the daemon's test refuses it.
#include <gtest/gtest.h>

#include <fstream>

#include "calib/core/error.hpp"
#include "calib/io/json_file.hpp"
#include "calib/io/session.hpp"
#include "calib/pipeline/line_pipeline.hpp"
#include "support/temp_dir.hpp"
#include "support/tolerance_cases.hpp"

namespace spancal {
namespace {

Session twoCameraSession(const std::filesystem::path& dir, Method m) {
  Session s;
  s.dir = dir;
  s.id = "tolerances";
  s.method = m;
  for (const char* name : {"cam1", "cam2"}) {
    CameraIntrinsics k;
    k.fx = k.fy = 1601;
    k.cx = 32;
    k.cy = 24;
    k.width = 64;
    k.height = 48;
    s.cameras.push_back({name, std::string("cameras/") + name + ".yaml", k});
  }
  s.base_camera = "cam1";
  if (m == Method::R) {
    s.rod.groups = {{"A", 0, {"cam1"}}, {"B", 2340, {"cam2"}}};
    s.placements.push_back(
        {0, {{"cam1", "A", "images/p000_cam1.png"}, {"cam2", "B", "images/p000_cam2.png"}}});
  } else {
    s.placements.push_back(
        {0, {{"cam1", "", "images/p000_cam1.png"}, {"cam2", "", "images/p000_cam2.png"}}});
  }
  return s;
}

// The session with `tolerances` (JSON text) put in; the error of loading it, "" if none.
std::string loadWith(const testing::TempDir& dir, Method m, const std::string& tolerances) {
  saveSession(twoCameraSession(dir.path(), m));
  nlohmann::json j = readJsonFile(dir.path() / kSessionFile);
  j["tolerances"] = nlohmann::json::parse(tolerances);
  std::ofstream(dir.path() / kSessionFile) << j.dump(2);
  try {
    loadSession(dir.path());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SessionTolerances, EveryKeyIsRead) {
  testing::TempDir dir;
  ASSERT_EQ(loadWith(dir, Method::R, testing::kFullTolerancesJson), "");
  testing::expectFullTolerances(loadSession(dir.path()).tolerances);
}

TEST(SessionTolerances, AbsentMeansExactAndStaysAbsent) {
  testing::TempDir dir;
  saveSession(twoCameraSession(dir.path(), Method::R));
  const Session s = loadSession(dir.path());
  EXPECT_FALSE(s.tolerances.given);
  EXPECT_FALSE(sessionToJson(s).contains("tolerances"));
}

// Written with the method's keys only, read back the same (and a written method-L session is
// not refused for the rod's keys it does not have).
TEST(SessionTolerances, RoundTripForBothMethods) {
  for (Method m : {Method::R, Method::L}) {
    testing::TempDir dir;
    Session s = twoCameraSession(dir.path(), m);
    s.tolerances.given = true;
    s.tolerances.intrinsics_sigma[0] = 0.5;
    s.tolerances.temperature_difference_k = -4;
    s.tolerances.temperature_sigma_k = 1;
    if (m == Method::R) {
      s.tolerances.rod_offset_sigma_mm = 0.03;
      s.tolerances.plate_scale_sigma = 2e-4;
    } else {
      s.tolerances.bar_scale_sigma = 1e-4;
      s.tolerances.bar_expansion_per_k = 8e-6;
    }
    saveSession(s);
    const nlohmann::json written = readJsonFile(dir.path() / kSessionFile);
    EXPECT_EQ(written["tolerances"].contains("bar_scale_sigma"), m == Method::L);
    EXPECT_EQ(written["tolerances"].contains("rod_offset_sigma_mm"), m == Method::R);
    const Session r = loadSession(dir.path());
    EXPECT_EQ(sessionToJson(r), sessionToJson(s)) << methodName(m);
    EXPECT_DOUBLE_EQ(r.tolerances.bar_expansion_per_k, m == Method::L ? 8e-6 : 3.2e-6);
  }
}

// Method L: the bar at its temperature (spacing and diameters by 1 + α·ΔT) and the
// temperature's 1σ in the bar's scale; without tolerances, the nominal bar.
TEST(SessionTolerances, MethodLBarFollowsTheTemperature) {
  testing::TempDir dir;
  Session s = twoCameraSession(dir.path(), Method::L);
  EXPECT_DOUBLE_EQ(lineTargetOf(s).spacing_mm, s.bar.spacing_mm);
  s.tolerances.given = true;
  s.tolerances.temperature_difference_k = 10;
  s.tolerances.temperature_sigma_k = 2;
  s.tolerances.bar_scale_sigma = 1e-4;
  const double stretch = 1 + 3.2e-6 * 10;
  const BarTargetConfig b = lineTargetOf(s);
  EXPECT_DOUBLE_EQ(b.spacing_mm, s.bar.spacing_mm * stretch);
  EXPECT_DOUBLE_EQ(b.diameter_mm, s.bar.diameter_mm * stretch);
  EXPECT_DOUBLE_EQ(b.marker_diameter_mm, s.bar.marker_diameter_mm * stretch);
  EXPECT_DOUBLE_EQ(lineUncertaintyOf(s).spacing_scale_sigma, std::hypot(1e-4, 3.2e-6 * 2));
}

TEST(SessionTolerances, EveryMistakeNamesTheFileAndTheKey) {
  for (const auto& c : testing::toleranceMistakes()) {
    testing::TempDir dir;
    const std::string msg = loadWith(dir, c.method, c.json);
    EXPECT_NE(msg.find((dir.path() / kSessionFile).string() + ": " + c.expect), std::string::npos)
        << c.what << ": " << msg;
  }
}

// JSON has no NaN or infinity; the text that tries is refused at its line, as is a number out
// of double's range and a table given as a number.
TEST(SessionTolerances, NonNumbersAreRefusedWhereTheyStand) {
  const std::pair<const char*, const char*> cases[] = {
      {R"({"rod_offset_sigma_mm": NaN})", "session.json:"},
      {R"({"rod_offset_sigma_mm": 1e999})",
       "tolerances.rod_offset_sigma_mm: invalid JSON: number overflow"},
      {R"({"intrinsics_sigma": 0.3})", "tolerances.intrinsics_sigma: expected an object"},
      {R"([0.3])", "tolerances: expected an object"},
  };
  for (const auto& [text, expect] : cases) {
    testing::TempDir dir;
    saveSession(twoCameraSession(dir.path(), Method::R));
    std::ifstream in(dir.path() / kSessionFile);
    std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto at = json.rfind('}');
    json = json.substr(0, at) + ",\n\"tolerances\": " + text + "\n}\n";
    std::ofstream(dir.path() / kSessionFile) << json;
    std::string msg;
    try {
      loadSession(dir.path());
    } catch (const InputError& e) {
      msg = e.what();
    }
    EXPECT_NE(msg.find(expect), std::string::npos) << text << " -> " << msg;
  }
}

}  // namespace
}  // namespace spancal
