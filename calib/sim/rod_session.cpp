#include "calib/sim/rod_session.hpp"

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

Session writeSimulatedRodSession(const std::filesystem::path& dir, const RodRig& rig,
                                 const RenderOptions& render_options) {
  if (std::filesystem::exists(dir) && !std::filesystem::is_empty(dir))
    throw InputError(dir.string() + ": output directory exists and is not empty");
  std::filesystem::create_directories(dir / "images");
  const CircleGridTarget target(rig.target);
  const PlanarScene scene = sceneFromCircleGrid(target);

  Session s;
  s.dir = dir;
  s.id = "sim-rod-" + std::to_string(render_options.seed);
  s.created = utcNowIso8601();
  s.method = Method::R;
  s.grid = rig.target;
  for (size_t k = 0; k < rig.camera_names.size(); ++k) {
    s.cameras.push_back(
        {rig.camera_names[k], "cameras/" + rig.camera_names[k] + ".yaml", rig.intrinsics[k]});
    s.rod.groups.push_back(
        {std::string(1, groupName(k)), rig.group_offsets_mm[k], {rig.camera_names[k]}});
  }
  s.base_camera = rig.camera_names.front();
  for (size_t p = 0; p < rig.T_base_rod.size(); ++p) {
    SessionPlacement placement;
    placement.index = static_cast<int>(p);
    for (size_t k = 0; k < rig.camera_names.size(); ++k) {
      char name[64];
      std::snprintf(name, sizeof name, "images/p%03zu_%s.png", p, rig.camera_names[k].c_str());
      RenderOptions ro = render_options;
      ro.seed = render_options.seed * 1000003u + p * 101u + k;
      const cv::Mat img = render(
          rig.intrinsics[k], rig.T_cam_target(static_cast<int>(k), static_cast<int>(p)), scene, ro);
      if (!cv::imwrite((dir / name).string(), img))
        throw InputError((dir / name).string() + ": cannot write image");
      placement.views.push_back({rig.camera_names[k], std::string(1, groupName(k)), name});
    }
    s.placements.push_back(placement);
  }
  saveSession(s);

  GroundTruth truth;
  truth.cameras = rig.camera_names;
  truth.T_base_cam = rig.T_base_cam;
  truth.T_base_rod = rig.T_base_rod;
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
