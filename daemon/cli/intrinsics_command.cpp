#include <cstdio>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "calib/core/error.hpp"
#include "calib/detect/circle_grid_detector.hpp"
#include "calib/intrinsics/intrinsics_calibration.hpp"
#include "calib/io/camera_model_file.hpp"
#include "calib/io/intrinsics_file.hpp"
#include "calib/io/json_file.hpp"
#include "calib/io/session.hpp"
#include "calib/pipeline/rod_pipeline.hpp"
#include "daemon/cli/commands.hpp"

namespace spancal::cli {

namespace {
struct IntrinsicsArgs {
  std::vector<std::string> images;
  std::string session;
  std::string out;
  std::string target;
  bool fit_k3 = false;
};

void printCalibration(const IntrinsicsCalibration& r, const std::vector<std::string>& used) {
  for (const auto& v : r.views)
    std::printf("  %s: %d circles, rms %.4f px\n", used[static_cast<size_t>(v.view)].c_str(),
                v.points, v.rms_px);
  const auto& c = r.intrinsics;
  std::printf("fx %.3f ± %.3f  fy %.3f ± %.3f  cx %.3f ± %.3f  cy %.3f ± %.3f px\n", c.fx,
              r.sigma[0], c.fy, r.sigma[1], c.cx, r.sigma[2], c.cy, r.sigma[3]);
  std::printf("k1 %.5f  k2 %.5f  p1 %.5f  p2 %.5f  k3 %.5f; rms %.4f px over %zu views\n",
              c.dist.k1, c.dist.k2, c.dist.p1, c.dist.p2, c.dist.k3, r.rms_px, r.views.size());
}

// The image-list form: one camera, its images in any order.
int calibrateImages(const IntrinsicsArgs& args, const IntrinsicsOptions& o) {
  CircleGridTargetConfig cfg;
  if (!args.target.empty()) {
    const nlohmann::json doc = readJsonFile(args.target);
    cfg = parseCircleGridTarget(JsonNode(doc, args.target, ""));
  }
  const CircleGridTarget target(cfg);
  std::vector<CircleObservations> views;
  std::vector<std::string> used;
  int width = 0, height = 0;
  for (const auto& file : args.images) {
    const cv::Mat img = cv::imread(file, cv::IMREAD_UNCHANGED);
    if (img.empty()) throw InputError(file + ": not a readable image");
    if (width == 0) {
      width = img.cols;
      height = img.rows;
    } else if (img.cols != width || img.rows != height) {
      throw InputError(file + ": image is " + std::to_string(img.cols) + "x" +
                       std::to_string(img.rows) + ", the first was " + std::to_string(width) + "x" +
                       std::to_string(height));
    }
    const CircleGridDetection d = detectCircleGrid(img, target);
    if (!d.found()) {
      std::printf("  %s: refused: %s\n", file.c_str(), d.reason.c_str());
      continue;
    }
    CircleObservations obs;
    for (const auto& c : d.circles) obs.push_back({c.id, c.centre_px});
    views.push_back(obs);
    used.push_back(file);
  }
  const IntrinsicsCalibration r = calibrateIntrinsics(target, views, width, height, o);
  printCalibration(r, used);
  saveIntrinsics(args.out, r.intrinsics, r.covariance);  // the extrinsic solve weighs it
  std::printf("wrote %s\n", args.out.c_str());
  return 0;
}

// The file a camera's intrinsics go to in --out (the camera model files' character rule:
// a camera's name never leaves the folder).
std::string intrinsicsFileOf(const std::string& camera) {
  return "intrinsics_" + cameraModelStem(camera).substr(std::string("camera_").size()) + ".yaml";
}

// The session form (issue 24): a session of free views only, every camera calibrated from its
// own free views (detected once, as a solve detects them). Every camera is calibrated before
// any file is written: a refusal leaves --out as it was.
int calibrateSession(const IntrinsicsArgs& args, const IntrinsicsOptions& o) {
  const Session s = loadSession(args.session);
  if (!s.placements.empty())
    throw InputError(s.dir.string() + ": the session has " + std::to_string(s.placements.size()) +
                     " placement(s): spancal solve calibrates it (its free views join the "
                     "joint adjustment); spancal intrinsics --session takes free views only");
  const SessionDetections detections =
      detectSession(s, *makeGridViewDetector(s.grid), sessionCameraModels(s));
  const CircleGridTarget target(s.grid);
  std::map<std::string, std::string> files;  // file name -> camera
  std::vector<IntrinsicsCalibration> results;
  for (const auto& cam : s.cameras) {
    const std::string file = intrinsicsFileOf(cam.name);
    if (!files.emplace(file, cam.name).second)
      throw InputError("cameras '" + files[file] + "' and '" + cam.name +
                       "' would both be written to " + file);
    std::vector<CircleObservations> views;
    std::vector<std::string> used;
    std::string refused;
    for (const auto& d : detections) {
      if (d.camera != cam.name) continue;
      if (!d.detection.found) {
        refused += "\n  " + d.where() + " (" + d.image + "): " + d.detection.reason;
        continue;
      }
      views.push_back(d.detection.circles);
      used.push_back(d.where() + " (" + d.image + ")");
    }
    std::printf("camera %s: %zu free view(s) found\n", cam.name.c_str(), views.size());
    try {
      results.push_back(
          calibrateIntrinsics(target, views, cam.intrinsics.width, cam.intrinsics.height, o));
    } catch (const InputError& e) {  // too few views, or a view too sparse
      throw InputError("camera '" + cam.name + "': " + e.what() +
                       (refused.empty() ? "" : "; refused:" + refused));
    } catch (const SolveError& e) {
      throw SolveError("camera '" + cam.name + "': " + e.what());
    }
    if (!refused.empty()) std::printf("  refused:%s\n", refused.c_str());
    printCalibration(results.back(), used);
  }
  std::filesystem::create_directories(args.out);
  for (std::size_t k = 0; k < s.cameras.size(); ++k) {
    const std::filesystem::path file =
        std::filesystem::path(args.out) / intrinsicsFileOf(s.cameras[k].name);
    saveIntrinsics(file, results[k].intrinsics, results[k].covariance);
    std::printf("wrote %s (camera %s)\n", file.string().c_str(), s.cameras[k].name.c_str());
  }
  return 0;
}

}  // namespace

Runner addIntrinsicsCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "intrinsics",
      "Calibrate one camera's intrinsics from >= 10 images of the circle-grid target, or every "
      "camera of a session of free views (--session)");
  auto args = std::make_shared<IntrinsicsArgs>();
  auto* images = cmd->add_option("IMAGES", args->images,
                                 "Images (8/16-bit, one channel), one per target attitude");
  auto* session = cmd->add_option(
      "--session", args->session,
      "A session of free views only (docs/session-format.md): every camera calibrated from its "
      "free views; --out is then a folder, one intrinsics_<camera>.yaml per camera");
  images->excludes(session);
  cmd->add_option("--out", args->out,
                  "Intrinsics YAML to write (OpenCV FileStorage); with --session a folder")
      ->required();
  cmd->add_option(
         "--target", args->target,
         "JSON file with the target object of docs/session-format.md (default: the paper's 7x7)")
      ->excludes(session);
  cmd->add_flag("--fit-k3", args->fit_k3, "Also estimate k3");
  return [args]() {
    IntrinsicsOptions o;
    o.fix_k3 = !args->fit_k3;
    if (!args->session.empty()) return calibrateSession(*args, o);
    if (args->images.empty())
      throw InputError("intrinsics: give the images (IMAGES...) or a session (--session DIR)");
    return calibrateImages(*args, o);
  };
}

}  // namespace spancal::cli
