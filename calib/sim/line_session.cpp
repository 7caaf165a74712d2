#include "calib/sim/line_session.hpp"

#include <map>
#include <opencv2/imgcodecs.hpp>

#include "calib/core/error.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "calib/sim/rod_session.hpp"

namespace spancal {

Session writeSimulatedLineSession(const std::filesystem::path& dir, LineSimConfig config) {
  if (std::filesystem::exists(dir) && !std::filesystem::is_empty(dir))
    throw InputError(dir.string() + ": output directory exists and is not empty");
  config.render = true;
  config.evaluation_placements = 0;
  const LineSimSession sim = simulateLineSession(config);
  std::filesystem::create_directories(dir / "images");

  Session s;
  s.dir = dir;
  s.id = "sim-line-" + std::to_string(config.seed);
  s.created = utcNowIso8601();
  s.method = Method::L;
  s.bar = sim.input.target;
  for (const auto& c : sim.input.cameras)
    s.cameras.push_back({c.name, "cameras/" + c.name + ".yaml", c.intrinsics});
  s.base_camera = s.cameras.front().name;
  std::map<int, SessionPlacement> placements;
  for (const LineSimImage& im : sim.images) {
    char name[96];
    std::snprintf(name, sizeof name, "images/p%03d_%s.png", im.placement, im.camera.c_str());
    if (!cv::imwrite((dir / name).string(), im.image))
      throw InputError((dir / name).string() + ": cannot write image");
    auto& p = placements[im.placement];
    p.index = im.placement;
    p.views.push_back({im.camera, "", name});
  }
  for (auto& [index, p] : placements) s.placements.push_back(p);
  saveSession(s);

  GroundTruth truth;
  for (const auto& c : sim.truth) {
    truth.cameras.push_back(c.name);
    truth.T_base_cam.push_back(c.T_base_cam);
  }
  truth.extra = {{"method", "L"},
                 {"noise_sigma", config.render_options.noise_sigma},
                 {"blur_sigma_px", config.render_options.blur_sigma_px},
                 {"seed", config.seed}};
  writeGroundTruth(dir / kGroundTruthFile, truth);
  return s;
}

}  // namespace spancal
