// spancal verify as an operator runs it: an unmoved rig holds (exit 0), a camera moved in the
// calibration's result record is named (exit 3), a camera the check cannot judge says so (exit
// 4), and the calibration is never touched; for method R and method L sessions. The calibration
// is a solved session here (its solution.json: daemon/cli/result_source.hpp); a committed
// revision is tested in tests/daemon/test_service_committed_result.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "calib/io/extrinsics_file.hpp"
#include "cli_run.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

using testing::CliRun;
namespace fs = std::filesystem;

nlohmann::json readJson(const fs::path& f) {
  std::ifstream in(f);
  return nlohmann::json::parse(in);
}
void writeJson(const fs::path& f, const nlohmann::json& j) { std::ofstream(f) << j.dump(2); }
std::string bytes(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// A copy of `from` whose session.json keeps only the placements `keep` says yes to, and only
// the views of cameras `camera_ok` says yes to.
fs::path subSession(const fs::path& from, const fs::path& to, const std::function<bool(int)>& keep,
                    const std::function<bool(const std::string&)>& camera_ok = nullptr) {
  fs::copy(from, to, fs::copy_options::recursive);
  nlohmann::json s = readJson(to / "session.json");
  nlohmann::json kept = nlohmann::json::array();
  for (auto p : s["placements"]) {
    if (!keep(p["index"].get<int>())) continue;
    if (camera_ok) {
      nlohmann::json views = nlohmann::json::array();
      for (const auto& v : p["views"])
        if (camera_ok(v["camera"].get<std::string>())) views.push_back(v);
      p["views"] = views;
    }
    kept.push_back(p);
  }
  s["placements"] = kept;
  writeJson(to / "session.json", s);
  return to;
}

// A copy of the solved session `calib` whose result record's cameras `edit` changed: a
// calibration that says something else than the images (recordMismatch cannot tell: the
// session and its images are the same).
fs::path editedRecord(const fs::path& calib, const fs::path& to,
                      const std::function<void(nlohmann::json& cameras)>& edit) {
  fs::copy(calib, to, fs::copy_options::recursive);
  // The copy is a session solved with its files written elsewhere (`spancal solve --out`): its
  // record alone, no manifest. (An edited record under a manifest is refused as damaged:
  // tests/daemon/test_committed_result.cpp.)
  fs::remove(to / "SHA256SUMS");
  nlohmann::json r = readJson(to / "solution.json");
  edit(r["solution"]["cameras"]);
  writeJson(to / "solution.json", r);
  return to;
}

// cam `name` 0.1 mm along base x and 20″ about it from where the record says.
void moveCamera(nlohmann::json& cameras, const std::string& name) {
  for (auto& c : cameras)
    if (c["name"] == name) {
      const double a = 20.0 / 206264.806;
      auto T = c["T_base_cam"];
      for (int col = 0; col < 3; ++col) {  // rotate about base x: rows 1, 2
        const double r1 = T[1][col], r2 = T[2][col];
        T[1][col] = std::cos(a) * r1 - std::sin(a) * r2;
        T[2][col] = std::sin(a) * r1 + std::cos(a) * r2;
      }
      T[0][3] = T[0][3].get<double>() + 0.1;
      c["T_base_cam"] = T;
    }
}

class Verify : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    const fs::path all = dir_->path() / "all";
    const CliRun sim = testing::runCli("simulate rod --out " + all.string() +
                                       " --cameras 3 --placements 6 --seed 21");
    ASSERT_EQ(sim.exit_code, 0) << sim.output;
    const nlohmann::json s = readJson(all / "session.json");
    last_ = s["placements"].back()["index"].get<int>();
    calib_ = subSession(all, dir_->path() / "calib", [](int p) { return p != last_; });
    const CliRun solve = testing::runCli("solve " + calib_.string() + " --no-leave-one-out");
    ASSERT_EQ(solve.exit_code, 0) << solve.output;
    cameras_.clear();
    for (const auto& c : s["cameras"]) cameras_.push_back(c["name"].get<std::string>());
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path checkSession(const std::string& name,
                               const std::function<bool(const std::string&)>& camera_ok = nullptr) {
    return subSession(
        dir_->path() / "all", dir_->path() / name, [](int p) { return p == last_; }, camera_ok);
  }
  static testing::TempDir* dir_;
  static fs::path calib_;
  static int last_;
  static std::vector<std::string> cameras_;
};
testing::TempDir* Verify::dir_ = nullptr;
fs::path Verify::calib_;
int Verify::last_ = 0;
std::vector<std::string> Verify::cameras_;

TEST_F(Verify, UnmovedRigHoldsAndTheCommittedFileIsUntouched) {
  const fs::path check = checkSession("unmoved");
  const fs::path committed = calib_ / kExtrinsicsJson;
  const std::string before = bytes(committed);
  const CliRun r = testing::runCli("verify " + check.string() + " --against " + committed.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("calibration holds"), std::string::npos) << r.output;
  EXPECT_EQ(bytes(committed), before);
  const nlohmann::json rec = readJson(check / "check.json");
  EXPECT_EQ(rec["format"], "spancal-check");
  EXPECT_EQ(rec["verdict"], "holds");
  EXPECT_EQ(rec["cameras"].size(), 3u);
  EXPECT_FALSE(fs::exists(check / kExtrinsicsJson));
}

TEST_F(Verify, MovedCameraIsNamed) {
  const fs::path check = checkSession("moved");
  // cam3 is now 0.1 mm / 20″ from where the calibration says.
  const fs::path moved = editedRecord(calib_, dir_->path() / "moved-calib",
                                      [](nlohmann::json& c) { moveCamera(c, cameras_[2]); });
  const CliRun r = testing::runCli("verify " + check.string() + " --against " + moved.string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find(cameras_[2] + " moved"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("recalibrate"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(cameras_[1] + " moved"), std::string::npos) << r.output;
  EXPECT_EQ(readJson(check / "check.json")["verdict"], "moved");
}

TEST_F(Verify, CameraNotInTheCheckCannotBeTold) {
  const fs::path check =
      checkSession("partial", [](const std::string& c) { return c != cameras_[1]; });
  const CliRun r = testing::runCli("verify " + check.string() + " --against " +
                                   (calib_ / kExtrinsicsJson).string());
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find(cameras_[1] + ": cannot tell"), std::string::npos) << r.output;
}

TEST_F(Verify, BadInputNamesTheFileAndWritesNothing) {
  const fs::path check = checkSession("bad");
  const CliRun missing = testing::runCli("verify " + check.string() + " --against " +
                                         (dir_->path() / "nope.json").string());
  EXPECT_EQ(missing.exit_code, 1) << missing.output;
  EXPECT_NE(missing.output.find("nope.json"), std::string::npos) << missing.output;
  EXPECT_FALSE(fs::exists(check / "check.json"));
  // A record without its covariances is refused, naming the key.
  const fs::path old = editedRecord(calib_, dir_->path() / "old-calib", [](nlohmann::json& cams) {
    for (auto& c : cams) c.erase("covariance");
  });
  const CliRun r = testing::runCli("verify " + check.string() + " --against " + old.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("covariance"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(check / "check.json"));
  EXPECT_EQ(testing::runCli("verify " + check.string()).exit_code, 2);
}

// Method L: a 3-camera bar session; the check is its last placement of each pair (one bar
// placement per pair determines 5 of each camera's 6 directions).
class VerifyLine : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    const fs::path all = dir_->path() / "all";
    const CliRun sim = testing::runCli("simulate line --out " + all.string() +
                                       " --cameras 3 --placements 10 --seed 21");
    ASSERT_EQ(sim.exit_code, 0) << sim.output;
    calib_ = subSession(all, dir_->path() / "calib", [](int p) { return p < 8; });
    const CliRun solve = testing::runCli("solve " + calib_.string() + " --no-leave-one-out");
    ASSERT_EQ(solve.exit_code, 0) << solve.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path checkSession(const std::string& name) {
    return subSession(dir_->path() / "all", dir_->path() / name, [](int p) { return p >= 8; });
  }
  static testing::TempDir* dir_;
  static fs::path calib_;
};
testing::TempDir* VerifyLine::dir_ = nullptr;
fs::path VerifyLine::calib_;

TEST_F(VerifyLine, UnmovedRigHoldsAMovedCameraIsNamed) {
  const fs::path committed = calib_ / kExtrinsicsJson;
  const nlohmann::json e = readJson(committed);
  EXPECT_EQ(e["method"], "L-bundle");
  for (const auto& c : e["cameras"]) EXPECT_GT(c["residual_dof"].get<double>(), 0) << c.dump();
  const fs::path check = checkSession("unmoved");
  const std::string before = bytes(committed);
  CliRun r = testing::runCli("verify " + check.string() + " --against " + committed.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("calibration holds"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("5 of 6 directions"), std::string::npos) << r.output;
  EXPECT_EQ(bytes(committed), before);
  nlohmann::json rec = readJson(check / "check.json");
  EXPECT_EQ(rec["method"], "L");
  EXPECT_EQ(rec["verdict"], "holds");
  EXPECT_EQ(rec["placements"], 2);

  // cam3 is now 0.1 mm along base x and 20″ about it from where the calibration says.
  const fs::path file = editedRecord(calib_, dir_->path() / "moved-calib",
                                     [](nlohmann::json& c) { moveCamera(c, "cam3"); });
  r = testing::runCli("verify " + check.string() + " --against " + file.string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("cam3 moved"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("cam2 moved"), std::string::npos) << r.output;
  EXPECT_EQ(readJson(check / "check.json")["verdict"], "moved");
}

}  // namespace
}  // namespace spancal
