// The result record (calib/io/result_record.hpp): written and read back whole, refused with the
// file and key named when it is truncated, mistyped, of another version, holds a NaN or an
// absurdly large array, and matched to its session only while session.json, its images' list and
// the intrinsics are those it was solved from.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "calib/core/error.hpp"
#include "calib/io/json_file.hpp"
#include "calib/io/result_record.hpp"
#include "session_fixture.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

using json = nlohmann::json;

CameraIntrinsics intrinsics(double fx) {
  CameraIntrinsics k;
  k.fx = fx, k.fy = fx + 1, k.cx = 32.5, k.cy = 24.25, k.skew = 0;
  k.dist.k1 = -0.1, k.dist.p2 = 1e-4;
  k.width = 64, k.height = 48;
  return k;
}

// A record with every part filled and no two figures alike (a field read into the wrong place
// shows).
ResultRecord sampleRecord(const Session& s) {
  ResultRecord r;
  r.written_by = "spancal test";
  r.created = "2026-12-18T12:00:00Z";
  r.session_id = s.id;
  r.session_fingerprint = sessionFingerprint(s);
  r.method = Method::R;
  r.leave_one_out_requested = true;
  r.projected_centre_model = true;
  for (const auto& c : s.cameras) {
    RecordInputCamera ic;
    ic.name = c.name;
    ic.intrinsics_file = c.intrinsics_file.string();
    ic.intrinsics = c.intrinsics;
    ic.covariance_source = "tolerances";
    ic.covariance(0, 0) = 0.09, ic.covariance(5, 5) = 1e-6;
    r.inputs.push_back(ic);
  }
  r.session_inputs = {{"target", {{"rows", 7}}}, {"tolerances", {{"plate_scale_sigma", 1e-4}}}};
  ExtrinsicsSolution& sol = r.solution;
  sol.method = "R-joint";
  sol.base_camera = "cam1";
  sol.sigma0_px = 0.0045;
  sol.dof = 321;
  for (int k = 0; k < 2; ++k) {
    CameraExtrinsics c;
    c.camera = k == 0 ? "cam1" : "cam2";
    c.T_base_cam = Eigen::Translation3d(10.0 * k, 2, 3) *
                   Eigen::AngleAxisd(0.1 * k, Eigen::Vector3d(1, 2, 3).normalized());
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) c.covariance(i, j) = k * (1e-6 * (i + 1) + 1e-8 * j);
    c.has_covariance_given_intrinsics = k == 1;
    c.covariance_given_intrinsics = 0.5 * c.covariance;
    c.sigma_rotation_arcsec = {0.1 * k, 0.2 * k, 0.3 * k};
    c.sigma_translation_mm = {0.01 * k, 0.02 * k, 0.03 * k};
    c.points = 100 + k;
    c.rms_px = 0.0044 + 0.0001 * k;
    c.intrinsics_refined = k == 1;
    c.intrinsics = intrinsics(1601.5 + k);
    c.intrinsics_covariance(1, 1) = 0.04 + k;
    c.intrinsics_shift_sigma[2] = -0.7 * k;
    c.residual_sigma_px = 0.0031 + k * 1e-4;
    c.residual_dof = 190.5 - k;
    c.has_budget = k == 1;
    c.budget = {c.camera, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
    sol.cameras.push_back(c);
    sol.views.push_back({0, c.camera, 100 + k, 0.0043 + k * 1e-4, 0.012 + k * 1e-3});
  }
  r.refined = {1.00002, 0.2, {0, 2340.01}, {0, 0.5}, 0.0046, 3};
  r.stages = {{"closed form", {{"cam1", 0.0051, 0, 0}, {"cam2", 0.0062, 1.25, 0.0125}}},
              {"joint adjustment", {{"cam1", 0.0044, 0, 0}, {"cam2", 0.0045, 0, 0}}}};
  // The joint covariance: cam2's pose, cam2's camera model, the second group's offset and the
  // plate scale, from a random factor (symmetric, positive definite, every entry distinct).
  const char* intr[10] = {"fx", "fy", "cx", "cy", "skew", "k1", "k2", "p1", "p2", "k3"};
  const char* pose[6] = {"dtheta_x", "dtheta_y", "dtheta_z", "dt_x", "dt_y", "dt_z"};
  JointCovariance& J = r.joint_covariance;
  for (int i = 0; i < 6; ++i)
    J.parameters.push_back({"cam2/T_base_cam", pose[i], i < 3 ? "rad" : "mm"});
  for (int i = 0; i < 10; ++i)
    J.parameters.push_back({"cam2/intrinsics", intr[i], i < 5 ? "px" : "1"});
  J.parameters.push_back({"rod/offset_g1", "offset_mm", "mm"});
  J.parameters.push_back({"target/scale", "scale", "1"});
  Eigen::MatrixXd F(18, 18);
  for (int i = 0; i < 18; ++i)
    for (int k = 0; k < 18; ++k) F(i, k) = std::sin(1.0 + i * 18 + k) + (i == k ? 3 : 0);
  J.matrix = F * F.transpose();
  for (int k = 0; k < 2; ++k) {
    RecordView v;
    v.placement = 0;
    v.camera = k == 0 ? "cam1" : "cam2";
    v.image = "images/p000_" + v.camera + ".png";
    v.found = true;
    v.circles = 2;
    v.centre_sigma_px = 0.002;
    v.fitted = true;
    v.points = {{3, {10.25, 11.5}, {1e-3, -2e-3}}, {4, {20.125, 21.5}, {-3e-3, 4e-3}}};
    v.T_cam_target = Pose(Eigen::Translation3d(0, 0, 900 + k));
    v.loo_rms_px = 0.006 + k * 1e-3;
    r.views.push_back(v);
  }
  r.views.push_back({1,
                     "cam2",
                     "images/p001_cam2.png",
                     false,
                     "target not found: blurred",
                     0,
                     0,
                     false,
                     {},
                     std::nullopt,
                     -1});
  r.model_fit = {true, false, "camera cam2: misfit", 0.0045, 0.0015, {{"cam2", 0.005, 3.3, 0.01}}};
  r.leave_one_out = {true,
                     0.006,
                     0.0045,
                     1.5,
                     0.02,
                     1,
                     {{0, true, "", 0.006, 1.5, 0.02}, {1, false, "one view", 0, 0, 0}}};
  r.method_check = {"Reverse calculation",     "why", {"placement", "rms"}, {{"1", "0.0002"}},
                    "rms deviation 0.0002 mm", ""};
  r.targets = {{0, {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}, {1, 1, 1}}, true}};
  r.gates = {{"max_rms_px", "fit", 0.0045, 0.5, true, true, " px"}};
  r.gates_source = "spancald [gates]";
  r.notes = {"a note"};
  return r;
}

TEST(ResultRecord, WrittenAndReadBackWhole) {
  testing::TempDir dir;
  const Session s = testing::smallRodSession(dir.path());
  const ResultRecord r = sampleRecord(s);
  const auto file = writeResultRecord(dir.path(), r);
  EXPECT_EQ(file, dir.path() / kResultRecordFile);
  const ResultRecord back = readResultRecord(file);
  // Everything written is read: the same record writes the same document, to the bit.
  EXPECT_EQ(resultRecordToJson(back), resultRecordToJson(r));
  EXPECT_EQ(back.solution.cameras[1].T_base_cam.matrix(),
            r.solution.cameras[1].T_base_cam.matrix());
  EXPECT_EQ(back.solution.cameras[1].covariance, r.solution.cameras[1].covariance);
  EXPECT_TRUE(back.solution.cameras[1].intrinsics_refined);
  EXPECT_FALSE(back.solution.cameras[0].intrinsics_refined);
  EXPECT_EQ(back.solution.cameras[1].intrinsics.fx, 1602.5);
  EXPECT_EQ(back.views[1].points[1].residual_px, r.views[1].points[1].residual_px);
  EXPECT_FALSE(back.views[2].T_cam_target.has_value());
  EXPECT_EQ(back.views[2].reason, "target not found: blurred");
  EXPECT_EQ(back.leave_one_out.placements[1].skipped, "one view");
  EXPECT_EQ(back.refined.group_offsets_mm[1], 2340.01);
  ASSERT_EQ(back.stages.size(), 2u);
  EXPECT_EQ(back.stages[0].cameras[1].rotation_change_arcsec, 1.25);
  EXPECT_EQ(back.inputs[1].covariance_source, "tolerances");
  EXPECT_EQ(back.session_inputs["tolerances"]["plate_scale_sigma"], 1e-4);
  EXPECT_TRUE(recordMismatch(back, s).empty()) << recordMismatch(back, s);
  EXPECT_EQ(back.joint_covariance.matrix, r.joint_covariance.matrix);
  EXPECT_EQ(back.joint_covariance.find("rod/offset_g1"), 16);
  EXPECT_EQ(back.joint_covariance.parameters[3].unit, "mm");
}

// The 1σ of the transform between two cameras from the record's joint covariance: with the
// base camera it is the camera's own block (in the other camera's frame); between two non-base
// cameras the cross block enters.
TEST(ResultRecord, RelativePoseSigmaUsesTheCrossBlock) {
  ResultRecord r;
  r.solution.base_camera = "cam1";
  const char* pose[6] = {"dtheta_x", "dtheta_y", "dtheta_z", "dt_x", "dt_y", "dt_z"};
  for (int k = 0; k < 3; ++k) {
    CameraExtrinsics c;
    c.camera = "cam" + std::to_string(k + 1);
    c.T_base_cam = Eigen::Translation3d(1000.0 * k, 0, 0) *
                   Eigen::AngleAxisd(0.05 * k, Eigen::Vector3d::UnitY());
    r.solution.cameras.push_back(c);
    if (k == 0) continue;
    for (int i = 0; i < 6; ++i)
      r.joint_covariance.parameters.push_back(
          {c.camera + "/T_base_cam", pose[i], i < 3 ? "rad" : "mm"});
  }
  // cam2 and cam3 with the same 1σ, correlated +0.9 on every axis: their relative pose is far
  // better known than either.
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(12, 12);
  for (int i = 0; i < 6; ++i) {
    const double v = i < 3 ? 1e-14 : 1e-4;  // rotation small: little lever arm over 1 m
    C(i, i) = C(i + 6, i + 6) = v;
    C(i, i + 6) = C(i + 6, i) = 0.9 * v;
  }
  r.joint_covariance.matrix = C;
  const RelativePoseSigma with_base = relativePoseSigma(r, "cam1", "cam2");
  EXPECT_NEAR(with_base.sigma_translation_mm.x(), 0.01, 1e-12);
  EXPECT_NEAR(with_base.sigma.translation_mm, std::sqrt(3e-4), 1e-12);
  const RelativePoseSigma pair = relativePoseSigma(r, "cam2", "cam3");
  EXPECT_LT(
      (pair.T_a_b.translation() - Eigen::Vector3d(1000 * std::cos(0.05), 0, 1000 * std::sin(0.05)))
          .norm(),
      1e-9);
  // Rotation: var(b − a) = 2 (1 − 0.9) v.
  EXPECT_NEAR(pair.sigma_rotation_arcsec.y(), std::sqrt(0.2e-14) * kRadToArcsec, 1e-9);
  EXPECT_NEAR(pair.sigma_translation_mm.x(), std::sqrt(0.2e-4), 1e-6);
  EXPECT_LT(pair.sigma.translation_mm, 0.6 * with_base.sigma.translation_mm);
  // Without a joint covariance the 1σ between two non-base cameras is refused.
  r.joint_covariance = {};
  try {
    relativePoseSigma(r, "cam2", "cam3");
    FAIL() << "no joint covariance, yet a relative 1σ";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("camera 'cam2' has no block in the joint covariance"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(relativePoseSigma(r, "cam1", "cam9"), InputError);
}

// The message of reading `doc` as a record (empty: it was read).
std::string readError(const json& doc) {
  try {
    resultRecordFromJson(doc, "/x/solution.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ResultRecord, BrokenFilesAreRefusedNamingTheFileAndKey) {
  testing::TempDir dir;
  const Session s = testing::smallRodSession(dir.path());
  const json good = resultRecordToJson(sampleRecord(s));
  ASSERT_EQ(readError(good), "");
  struct Case {
    const char* what;
    std::function<void(json&)> edit;
    const char* expect;
  };
  const std::vector<Case> cases = {
      {"another format", [](json& j) { j["format"] = "spancal-extrinsics"; },
       "/x/solution.json: format: expected \"spancal-result\""},
      {"a version-1 record (no joint covariance)", [](json& j) { j["version"] = 1; },
       "/x/solution.json: version: version 1 is not one this spancal (2) reads: solve the "
       "session again"},
      {"version as text", [](json& j) { j["version"] = "2"; },
       "/x/solution.json: version: expected an integer"},
      {"a NaN written as null", [](json& j) { j["solution"]["cameras"][1]["rms_px"] = nullptr; },
       "/x/solution.json: solution.cameras[1].rms_px: expected a number"},
      {"a missing key", [](json& j) { j["solution"]["cameras"][0].erase("T_base_cam"); },
       "/x/solution.json: solution.cameras[0].T_base_cam: missing required key"},
      {"a point of the wrong shape",
       [](json& j) {
         j["views"][0]["points"][1] = {1, 2};
       },
       "/x/solution.json: views[0].points[1]: expected [id, x, y, residual x, residual y]"},
      {"a point id as text", [](json& j) { j["views"][0]["points"][0][0] = "3"; },
       "/x/solution.json: views[0].points[0][0]: expected an integer"},
      {"an unknown camera", [](json& j) { j["views"][1]["camera"] = "cam9"; },
       "/x/solution.json: views[1].camera: camera 'cam9' is not in the solution"},
      {"not a rigid transform",
       [](json& j) { j["solution"]["cameras"][1]["T_base_cam"][0][0] = 2; },
       "/x/solution.json: solution.cameras[1].T_base_cam: not a rigid transform"},
      {"a 5x6 covariance", [](json& j) { j["solution"]["cameras"][1]["covariance"].erase(0); },
       "/x/solution.json: solution.cameras[1].covariance: expected a 6x6 matrix"},
      {"a negative count", [](json& j) { j["solution"]["cameras"][0]["points"] = -1; },
       "/x/solution.json: solution.cameras[0].points: expected a count >= 0"},
      {"flag as a number", [](json& j) { j["views"][0]["fitted"] = 1; },
       "/x/solution.json: views[0].fitted: expected true or false"},
      {"a stage's change below zero",
       [](json& j) { j["stages"][0]["cameras"][1]["translation_change_mm"] = -1; },
       "/x/solution.json: stages[0].cameras[1].translation_change_mm: expected a number >= 0"},
      {"a table row short of a cell",
       [](json& j) { j["checks"]["method_check"]["rows"][0] = {"1"}; },
       "/x/solution.json: checks.method_check.rows[0]: expected 2 cells"},
      {"a huge view list",
       [](json& j) {
         j["views"] = json::array();
         for (int i = 0; i <= kMaxRecordViews; ++i) j["views"].push_back(0);
       },
       "/x/solution.json: views: array of 32001 elements (at most 32000)"},
      {"a huge point list",
       [](json& j) {
         json& p = j["views"][0]["points"];
         for (int i = 0; i <= kMaxRecordViewPoints; ++i) p.push_back(0);
       },
       "/x/solution.json: views[0].points: array of 9804 elements (at most 9801)"},
      {"an unknown method", [](json& j) { j["method"] = "X"; },
       "/x/solution.json: method: expected \"R\" or \"L\""},
      {"no joint covariance", [](json& j) { j.erase("joint_covariance"); },
       "/x/solution.json: joint_covariance: missing required key"},
      {"a NaN in the joint covariance",
       [](json& j) { j["joint_covariance"]["matrix"][3][5] = nullptr; },
       "/x/solution.json: joint_covariance.matrix[3][5]: expected a number"},
      {"an asymmetric joint covariance",
       [](json& j) {
         json& m = j["joint_covariance"]["matrix"];
         m[2][7] = m[2][7].get<double>() * 1.001;
       },
       "/x/solution.json: joint_covariance.matrix: not symmetric: [7][2]"},
      {"a joint covariance short of a row",
       [](json& j) { j["joint_covariance"]["matrix"].erase(17); },
       "/x/solution.json: joint_covariance.matrix: expected a 18x18 matrix"},
      {"a joint covariance row short of a number",
       [](json& j) { j["joint_covariance"]["matrix"][4].erase(0); },
       "/x/solution.json: joint_covariance.matrix[4]: expected 18 numbers"},
      {"a parameter more than the matrix",
       [](json& j) {
         j["joint_covariance"]["parameters"].push_back(
             {{"block", "rod/offset_g2"}, {"component", "offset_mm"}, {"unit", "mm"}});
       },
       "/x/solution.json: joint_covariance.matrix: expected a 19x19 matrix"},
      {"a negative variance", [](json& j) { j["joint_covariance"]["matrix"][17][17] = -1.0; },
       "/x/solution.json: joint_covariance.matrix[17]: negative variance on the diagonal"},
      {"a pose in degrees", [](json& j) { j["joint_covariance"]["parameters"][1]["unit"] = "deg"; },
       "/x/solution.json: joint_covariance.parameters[1]: expected {block: cam2/T_base_cam, "
       "component: dtheta_y, unit: rad}"},
      {"the base camera's pose",
       [](json& j) {
         for (int i = 0; i < 6; ++i)
           j["joint_covariance"]["parameters"][i]["block"] = "cam1/T_base_cam";
       },
       "/x/solution.json: joint_covariance.parameters[0].block: 'cam1/T_base_cam' is not a block"},
      {"an unknown camera's model",
       [](json& j) {
         for (int i = 6; i < 16; ++i)
           j["joint_covariance"]["parameters"][i]["block"] = "cam7/intrinsics";
       },
       "/x/solution.json: joint_covariance.parameters[6].block: 'cam7/intrinsics' is not a block"},
      {"a block cut short",
       [](json& j) { j["joint_covariance"]["parameters"][5]["block"] = "target/scale"; },
       "/x/solution.json: joint_covariance.parameters[5]: expected {block: cam2/T_base_cam"},
      {"a huge parameter list",
       [](json& j) {
         json& p = j["joint_covariance"]["parameters"];
         for (int i = 0; i <= kMaxJointParameters; ++i) p.push_back(0);
       },
       "/x/solution.json: joint_covariance.parameters: array of 1108 elements (at most 1089)"},
      {"a top level array", [](json& j) { j = json::array(); },
       "/x/solution.json: top level: expected an object"},
  };
  for (const auto& c : cases) {
    json j = good;
    c.edit(j);
    const std::string msg = readError(j);
    EXPECT_EQ(msg.rfind(c.expect, 0), 0u) << c.what << ": " << msg;
  }
}

TEST(ResultRecord, ATruncatedFileIsRefusedWithWhereItEnds) {
  testing::TempDir dir;
  const Session s = testing::smallRodSession(dir.path());
  const auto file = writeResultRecord(dir.path(), sampleRecord(s));
  std::filesystem::resize_file(file, std::filesystem::file_size(file) / 2);
  try {
    readResultRecord(file);
    FAIL() << "a truncated record was read";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(file.string() + ":", 0), 0u) << msg;
    EXPECT_NE(msg.find("invalid JSON"), std::string::npos) << msg;
  }
}

TEST(ResultRecord, ANonFiniteFigureIsRefusedWhenWritten) {
  testing::TempDir dir;
  const Session s = testing::smallRodSession(dir.path());
  ResultRecord r = sampleRecord(s);
  r.views[1].points[0].residual_px.y() = std::numeric_limits<double>::quiet_NaN();
  try {
    writeResultRecord(dir.path(), r);
    FAIL() << "a NaN was written";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "result record: views[1].points[0][4] is not a finite number");
  }
  EXPECT_FALSE(std::filesystem::exists(dir.path() / kResultRecordFile));
  r = sampleRecord(s);
  r.solution.cameras[0].covariance(2, 3) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(resultRecordToJson(r), InputError);
  r = sampleRecord(s);
  r.joint_covariance.matrix(4, 4) = std::numeric_limits<double>::quiet_NaN();
  try {
    resultRecordToJson(r);
    FAIL() << "a NaN in the joint covariance was written";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "result record: joint_covariance.matrix[4][4] is not a finite number");
  }
  r = sampleRecord(s);
  r.joint_covariance.parameters.pop_back();
  try {
    resultRecordToJson(r);
    FAIL() << "a joint covariance of 17 parameters and 18 rows was written";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "result record: joint_covariance: 17 parameters for a 18x18 matrix");
  }
}

TEST(ResultRecord, BelongsToItsSessionOnlyAsSolved) {
  testing::TempDir dir;
  Session s = testing::smallRodSession(dir.path());
  const ResultRecord r = sampleRecord(s);
  EXPECT_EQ(recordMismatch(r, loadSession(dir.path())), "");
  // Images removed after the solve: the record still describes the session.
  std::filesystem::remove_all(dir.path() / "images");
  EXPECT_EQ(recordMismatch(r, loadSession(dir.path())), "");
  // Another view in session.json: not the session solved.
  s.placements[0].views.pop_back();
  saveSession(s);
  EXPECT_NE(recordMismatch(r, loadSession(dir.path()))
                .find("session.json or its list of images "
                      "changed since the solve"),
            std::string::npos);
  // The same session.json with an intrinsics file changed.
  testing::TempDir dir2;
  Session t = testing::smallRodSession(dir2.path());
  const ResultRecord rt = sampleRecord(t);
  t.cameras[1].intrinsics.fx += 0.5;
  saveSession(t);
  EXPECT_EQ(recordMismatch(rt, loadSession(dir2.path())),
            "camera 'cam2': its intrinsics file changed since the solve");
  ResultRecord other = rt;
  other.session_id = "another";
  EXPECT_EQ(recordMismatch(other, t), "it is the record of session 'another', not of 'limits'");
}

}  // namespace
}  // namespace spancal
