#include "calib/sim/rod_session.hpp"

#include <map>
#include <opencv2/imgcodecs.hpp>

#include "calib/core/error.hpp"
#include "calib/io/atomic_file.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "calib/io/json_file.hpp"

namespace spancal {

namespace {

nlohmann::json poseJson(const Pose& T) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({T(r, 0), T(r, 1), T(r, 2), T(r, 3)});
  return rows;
}

Pose poseFromJson(const JsonNode& n) {
  if (n.size() != 4) n.fail("expected a 4x4 matrix");
  Eigen::Matrix4d m;
  for (size_t r = 0; r < 4; ++r)
    for (size_t c = 0; c < 4; ++c)
      m(static_cast<int>(r), static_cast<int>(c)) = n.at(r).at(c).number();
  Pose T;
  T.matrix() = m;
  return T;
}

char groupName(size_t k) { return static_cast<char>('A' + k); }

}  // namespace

Session writeSimulatedRodSession(const std::filesystem::path& dir, const RodSimulation& sim,
                                 const RenderOptions& render_options) {
  if (std::filesystem::exists(dir) && !std::filesystem::is_empty(dir))
    throw InputError(dir.string() + ": output directory exists and is not empty");
  std::filesystem::create_directories(dir / "images");
  const RodInput& in = sim.input;
  const CircleGridTarget target(in.target);
  const PlanarScene scene = sceneFromCircleGrid(target);

  Session s;
  s.dir = dir;
  s.id = "sim-rod-" + std::to_string(render_options.seed);
  s.created = utcNowIso8601();
  s.method = Method::R;
  s.grid = in.target;
  s.rod.direction_target = in.rod.direction_target;
  for (size_t g = 0; g < in.rod.group_offsets_mm.size(); ++g) {
    RodGroupSpec spec{std::string(1, groupName(g)), in.rod.group_offsets_mm[g], {}};
    for (const auto& [camera, group] : in.rod.camera_group)
      if (group == static_cast<int>(g)) spec.cameras.push_back(camera);
    s.rod.groups.push_back(spec);
  }
  for (const auto& c : in.cameras)
    s.cameras.push_back({c.name, "cameras/" + c.name + ".yaml", c.intrinsics});
  s.base_camera = baseCameraName(in);

  std::map<int, SessionPlacement> placements;
  for (const TargetView& v : in.views) {
    const int cam = s.cameraIndex(v.camera);
    const int group = v.group >= 0 ? v.group : in.rod.camera_group.at(v.camera);
    const Pose T_cam_target = sim.truth.T_base_cam[static_cast<size_t>(cam)].inverse() *
                              sim.truth.T_base_rod.at(v.placement) *
                              Pose(Eigen::Translation3d(in.rod.offset(group)));
    char name[96];
    std::snprintf(name, sizeof name, "images/p%03d_%s.png", v.placement, v.camera.c_str());
    RenderOptions ro = render_options;
    ro.seed = render_options.seed * 1000003u + static_cast<uint64_t>(v.placement) * 101u +
              static_cast<uint64_t>(cam);
    const cv::Mat img =
        render(in.cameras[static_cast<size_t>(cam)].intrinsics, T_cam_target, scene, ro);
    if (!cv::imwrite((dir / name).string(), img))
      throw InputError((dir / name).string() + ": cannot write image");
    auto& placement = placements[v.placement];
    placement.index = v.placement;
    placement.views.push_back(
        {v.camera, std::string(1, groupName(static_cast<size_t>(group))), name});
  }
  for (auto& [index, placement] : placements) s.placements.push_back(placement);
  saveSession(s);

  GroundTruth truth;
  for (const auto& c : in.cameras) truth.cameras.push_back(c.name);
  truth.T_base_cam = sim.truth.T_base_cam;
  for (const auto& [p, T] : sim.truth.T_base_rod) truth.T_base_rod.push_back(T);
  truth.extra = {{"blur_sigma_px", render_options.blur_sigma_px},
                 {"noise_sigma", render_options.noise_sigma},
                 {"bit_depth", render_options.bit_depth},
                 {"supersample", render_options.supersample},
                 {"seed", render_options.seed}};
  writeGroundTruth(dir / kGroundTruthFile, truth);
  return s;
}

void writeGroundTruth(const std::filesystem::path& file, const GroundTruth& t) {
  nlohmann::json j;
  j["format"] = "spancal-ground-truth";
  for (size_t k = 0; k < t.cameras.size(); ++k)
    j["cameras"].push_back({{"name", t.cameras[k]}, {"T_base_cam", poseJson(t.T_base_cam[k])}});
  j["T_base_rod"] = nlohmann::json::array();
  for (const auto& T : t.T_base_rod) j["T_base_rod"].push_back(poseJson(T));
  j["render"] = t.extra;
  writeFileAtomically(file, j.dump(2) + "\n");
}

GroundTruth readGroundTruth(const std::filesystem::path& file) {
  const nlohmann::json doc = readJsonFile(file);
  const JsonNode root(doc, file.string(), "");
  GroundTruth t;
  const JsonNode cams = root.at("cameras");
  for (size_t k = 0; k < cams.size(); ++k) {
    t.cameras.push_back(cams.at(k).at("name").string());
    t.T_base_cam.push_back(poseFromJson(cams.at(k).at("T_base_cam")));
  }
  if (root.has("T_base_rod")) {
    const JsonNode rods = root.at("T_base_rod");
    for (size_t p = 0; p < rods.size(); ++p) t.T_base_rod.push_back(poseFromJson(rods.at(p)));
  }
  if (root.has("render")) t.extra = root.at("render").value();
  return t;
}

}  // namespace spancal
