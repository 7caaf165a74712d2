#include <cstdio>
#include <opencv2/imgcodecs.hpp>

#include "calib/core/error.hpp"
#include "calib/detect/circle_grid_detector.hpp"
#include "calib/intrinsics/intrinsics_calibration.hpp"
#include "calib/io/intrinsics_file.hpp"
#include "calib/io/json_file.hpp"
#include "calib/io/session.hpp"
#include "daemon/cli/commands.hpp"

namespace spancal::cli {

namespace {
struct IntrinsicsArgs {
  std::vector<std::string> images;
  std::string out;
  std::string target;
  bool fit_k3 = false;
};
}  // namespace

Runner addIntrinsicsCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "intrinsics",
      "Calibrate one camera's intrinsics from >= 10 images of the circle-grid target");
  auto args = std::make_shared<IntrinsicsArgs>();
  cmd->add_option("IMAGES", args->images, "Images (8/16-bit, one channel), one per target attitude")
      ->required();
  cmd->add_option("--out", args->out, "Intrinsics YAML to write (OpenCV FileStorage)")->required();
  cmd->add_option(
      "--target", args->target,
      "JSON file with the target object of docs/session-format.md (default: the paper's 7x7)");
  cmd->add_flag("--fit-k3", args->fit_k3, "Also estimate k3");
  return [args]() {
    CircleGridTargetConfig cfg;
    if (!args->target.empty()) {
      const nlohmann::json doc = readJsonFile(args->target);
      cfg = parseCircleGridTarget(JsonNode(doc, args->target, ""));
    }
    const CircleGridTarget target(cfg);
    std::vector<CircleObservations> views;
    std::vector<std::string> used;
    int width = 0, height = 0;
    for (const auto& file : args->images) {
      const cv::Mat img = cv::imread(file, cv::IMREAD_UNCHANGED);
      if (img.empty()) throw InputError(file + ": not a readable image");
      if (width == 0) {
        width = img.cols;
        height = img.rows;
      } else if (img.cols != width || img.rows != height) {
        throw InputError(file + ": image is " + std::to_string(img.cols) + "x" +
                         std::to_string(img.rows) + ", the first was " + std::to_string(width) +
                         "x" + std::to_string(height));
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
    IntrinsicsOptions o;
    o.fix_k3 = !args->fit_k3;
    const IntrinsicsCalibration r = calibrateIntrinsics(target, views, width, height, o);
    for (const auto& v : r.views)
      std::printf("  %s: %d circles, rms %.4f px\n", used[static_cast<size_t>(v.view)].c_str(),
                  v.points, v.rms_px);
    const auto& c = r.intrinsics;
    std::printf("fx %.3f ± %.3f  fy %.3f ± %.3f  cx %.3f ± %.3f  cy %.3f ± %.3f px\n", c.fx,
                r.sigma[0], c.fy, r.sigma[1], c.cx, r.sigma[2], c.cy, r.sigma[3]);
    std::printf("k1 %.5f  k2 %.5f  p1 %.5f  p2 %.5f  k3 %.5f; rms %.4f px over %zu views\n",
                c.dist.k1, c.dist.k2, c.dist.p1, c.dist.p2, c.dist.k3, r.rms_px, r.views.size());
    saveIntrinsics(args->out, c, r.covariance);  // the extrinsic solve weighs it (issue 12)
    std::printf("wrote %s\n", args->out.c_str());
    return 0;
  };
}

}  // namespace spancal::cli
