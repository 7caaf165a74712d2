// Issue 19: the committed revision is a set of camera models. A method-R session on the fake
// cameras with [tolerances] stated and both intrinsics files off by about 1σ: the joint
// adjustment refines the intrinsics, and every consumer of the commit gets the refined ones —
// the per-camera OpenCV YAML and mrcal .cameramodel, the JSON and YAML, the Kalibr export.
// Reprojecting the session's detections with the model files gives the solver's residuals;
// python3-mrcal loads each .cameramodel and projects as spancal's camera model does.
#include <fstream>
#include <iterator>
#include <regex>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "calib/io/camera_model_file.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "calib/io/intrinsics_file.hpp"
#include "calib/optim/pose_refinement.hpp"
#include "calib/pipeline/rod_pipeline.hpp"
#include "calib/rod/rod_problem.hpp"
#include "daemon/common/commit_store.hpp"
#include "daemon/spancald/demo_rig.hpp"
#include "daemon/spancald/real_seams.hpp"
#include "mrcal_check.hpp"
#include "service_harness.hpp"
#include "support/cannot_run.hpp"
#include "support/temp_dir.hpp"

namespace spancal::daemon {
namespace {

using namespace spancal::testing;
namespace fs = std::filesystem;

// 100 points in the base frame that camera `c` sees across its image at 1–3 m, and where
// spancal's own camera model puts them.
void pointsSeenBy(const CameraExtrinsics& c, std::vector<Eigen::Vector3d>& p_base,
                  std::vector<Eigen::Vector2d>& px) {
  const CameraIntrinsics& k = c.intrinsics;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) {
      const Eigen::Vector2d pix(k.width * (0.05 + 0.1 * i), k.height * (0.05 + 0.1 * j));
      const Eigen::Vector2d xn = k.pixelToNormalised(pix);
      const double z = 1000 + 200 * ((i + j) % 11);
      const Eigen::Vector3d p_cam(xn.x() * z, xn.y() * z, z);
      p_base.push_back(c.T_base_cam * p_cam);
      px.push_back(k.project(c.T_base_cam.inverse() * p_base.back()));
    }
}

TEST(ServiceCameraModels, RefinedIntrinsicsReachEveryConsumerOfTheCommit) {
  TempDir dir;
  DemoRigOptions o;
  o.method = Method::R;
  o.cameras = 2;
  o.placements = 3;
  o.seed = 5;
  DemoRig rig(dir.path(), o);
  // Both intrinsics files off by 1σ of the stated tolerance (fx, fy, cx, cy), in both senses.
  const double sigma = 0.3;
  std::vector<CameraIntrinsics> given, truth;  // truth: what the views were rendered with
  for (std::size_t k = 0; k < rig.session().cameras.size(); ++k) {
    const SessionCamera& cam = rig.session().cameras[k];
    truth.push_back(cam.intrinsics);
    CameraIntrinsics off = cam.intrinsics;
    const double s = k == 0 ? 1 : -1;
    off.fx += s * sigma, off.fy -= s * sigma, off.cx += sigma, off.cy -= s * sigma;
    saveIntrinsics(rig.session().dir / cam.intrinsics_file, off);
    given.push_back(off);
  }
  const DaemonConfig config =
      parseConfig(rig.configText(dir.path(),
                                 "[gates]\nmin_views_per_camera = 3\n[tolerances]\n"
                                 "intrinsics_sigma = { fx = 0.3, fy = 0.3, cx = 0.3, cy = 0.3 }\n"),
                  dir.path() / "spancald.toml");
  ServiceParts parts;
  std::vector<std::string> names;
  for (const auto& c : config.cameras) names.push_back(c.name);
  parts.frames = std::make_unique<RigFrameSource>(rig.rigConfig(config), names,
                                                  std::chrono::milliseconds(5000), rig.openers());
  parts.detector = makeDetector(config);
  parts.solver = makeSolver(config);
  std::string kalibr, session_id;
  {
    Running r(config, std::move(parts));
    ControlClient c(r.config.control.socket.string());
    ASSERT_TRUE(c.connected());
    ASSERT_EQ(request(c, R"({"cmd":"start"})")["ok"], true);
    runPlan(r, c, [&](const json& s) {
      rig.show(s["placement"].get<int>() - 1, s["group"].get<std::string>());
    });
    const json s = waitStatus(
        c, [](const json& j) { return j["phase"] == "idle"; }, 120);
    ASSERT_TRUE(s["committed"].is_object()) << s.dump();
    session_id = s["committed"]["session_id"];
    const json k = request(c, R"({"cmd":"export","format":"kalibr"})");
    ASSERT_EQ(k["ok"], true) << k.dump();
    kalibr = k["content"];
  }
  const fs::path out = config.output.dir;
  const fs::path rev = fs::canonical(out / kCurrentLink);  // resolved once
  ASSERT_EQ(std::system(("cd '" + rev.string() + "' && sha256sum --quiet -c SHA256SUMS").c_str()),
            0);
  const ExtrinsicsSolution committed = readExtrinsicsJson(rev / kExtrinsicsJson);
  ASSERT_EQ(committed.cameras.size(), 2u);

  // The model files hold the refined intrinsics, bit for bit the JSON's, and not the files'.
  std::vector<CameraIntrinsics> model;
  for (std::size_t k = 0; k < 2; ++k) {
    const CameraExtrinsics& c = committed.cameras[k];
    EXPECT_TRUE(c.intrinsics_refined) << c.camera;
    const fs::path yaml = rev / (cameraModelStem(c.camera) + ".yaml");
    cv::FileStorage fs(yaml.string(), cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened()) << yaml;
    EXPECT_EQ(std::string(fs["intrinsics_source"]), "refined");
    cv::Mat K, D, T;
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> D;
    fs["T_base_cam"] >> T;
    EXPECT_EQ(K.at<double>(0, 0), c.intrinsics.fx);
    EXPECT_EQ(K.at<double>(1, 1), c.intrinsics.fy);
    EXPECT_EQ(K.at<double>(0, 2), c.intrinsics.cx);
    EXPECT_EQ(K.at<double>(1, 2), c.intrinsics.cy);
    for (int i = 0; i < 5; ++i) EXPECT_EQ(D.at<double>(0, i), c.intrinsics.dist.asArray()[i]);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) EXPECT_EQ(T.at<double>(i, j), c.T_base_cam.matrix()(i, j));
    model.push_back(loadIntrinsics(yaml));
    std::printf("%s: fx file %.4f refined %.4f true %.4f | cx file %.4f refined %.4f true %.4f\n",
                c.camera.c_str(), given[k].fx, c.intrinsics.fx, truth[k].fx, given[k].cx,
                c.intrinsics.cx, truth[k].cx);
    EXPECT_GT(std::abs(c.intrinsics.fx - given[k].fx), 0.01 * sigma) << "fx not refined";
  }

  // Reprojecting the session's detections with the model files (and the committed T_base_cam)
  // gives the solver's residuals; with the intrinsics files it does not.
  const Session recorded = loadSession(config.sessions.dir / session_id);
  const RodPipelineResult offline = solveRodSession(recorded);
  const RodInput refined = refinedRodInput(offline.input, offline.joint.refined);
  const std::vector<TargetView> views = validateRodInput(refined);
  const CircleGridTarget target(refined.target);
  auto rms = [&](const std::vector<CameraIntrinsics>& intr, std::size_t cam) {
    double ss = 0;
    int n = 0;
    for (const auto& v : views) {
      if (v.camera != committed.cameras[cam].camera) continue;
      const Pose T = committed.cameras[cam].T_base_cam.inverse() *
                     offline.joint.parameters.T_base_rod.at(v.placement) *
                     Pose(Eigen::Translation3d(refined.rod.offset(v.group)));
      const ViewFit f = viewFit(intr[cam], target, v.circles, T, CentreModel::AreaCentroid);
      ss += f.ssr_px2;
      n += f.points;
    }
    return std::sqrt(ss / n);
  };
  for (std::size_t k = 0; k < 2; ++k) {
    const double with_models = rms(model, k), with_files = rms(given, k);
    std::printf(
        "%s: reprojection rms with the model files %.5f px (solver %.5f px), with the "
        "intrinsics files %.5f px\n",
        committed.cameras[k].camera.c_str(), with_models, committed.cameras[k].rms_px, with_files);
    EXPECT_NEAR(with_models, committed.cameras[k].rms_px, 1e-6 * committed.cameras[k].rms_px);
    EXPECT_GT(with_files, 1.5 * with_models) << "the files' intrinsics fit as well: no test";
  }

  // python3-mrcal loads each .cameramodel and projects 100 points as spancal's model does.
  bool mrcal_ran = false;
  for (const auto& c : committed.cameras) {
    std::vector<Eigen::Vector3d> p_base;
    std::vector<Eigen::Vector2d> px;
    pointsSeenBy(c, p_base, px);
    const MrcalProjection m =
        mrcalProject(rev / (cameraModelStem(c.camera) + ".cameramodel"), p_base, dir.path());
    if (!requireMrcal(m)) break;
    mrcal_ran = true;
    EXPECT_EQ(m.lensmodel, "LENSMODEL_OPENCV5");
    EXPECT_EQ(m.width, c.intrinsics.width);
    ASSERT_EQ(m.px.size(), 100u) << m.error;
    double worst = 0;
    for (std::size_t i = 0; i < 100; ++i) worst = std::max(worst, (m.px[i] - px[i]).norm());
    std::printf("%s: mrcal vs spancal, 100 points: largest difference %.3g px\n", c.camera.c_str(),
                worst);
    EXPECT_LT(worst, 1e-6) << c.camera;
  }

  // The Kalibr export: the refined intrinsics, cameras in spancal's order and named.
  for (std::size_t k = 0; k < 2; ++k) {
    const CameraExtrinsics& c = committed.cameras[k];
    const std::string head = "cam" + std::to_string(k) + ":\n";
    const auto at = kalibr.find(head);
    ASSERT_NE(at, std::string::npos) << kalibr;
    std::smatch mm;
    const std::string rest = kalibr.substr(at);
    ASSERT_TRUE(std::regex_search(
        rest, mm, std::regex(R"(intrinsics: \[([^,]+), ([^,]+), ([^,]+), ([^\]]+)\])")))
        << rest;
    EXPECT_EQ(std::stod(mm[1]), c.intrinsics.fx) << kalibr;
    EXPECT_EQ(std::stod(mm[3]), c.intrinsics.cx) << kalibr;
    EXPECT_NE(kalibr.find("# cam" + std::to_string(k) + " = spancal camera '" + c.camera +
                          "', intrinsics refined"),
              std::string::npos)
        << kalibr;
  }
  if (!mrcal_ran) SPANCAL_CANNOT_RUN("python3-mrcal is not installed: the mrcal part did not run");
}

}  // namespace
}  // namespace spancal::daemon
