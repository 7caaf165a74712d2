#include "calib/sim/line_mistakes.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "calib/sim/line_session.hpp"
#include "calib/sim/rod_mistakes.hpp"

namespace spancal {

namespace {

CameraIntrinsics lens(int width, int height, double f, double cx, double cy, double k1) {
  CameraIntrinsics c;
  c.width = width, c.height = height;
  c.fx = f, c.fy = f * 1.0003, c.cx = cx, c.cy = cy;
  c.dist.k1 = k1;
  return c;
}

// A camera at `at` (mm, base frame) turned by `yaw` about the base's y axis and `pitch` about
// its x axis (degrees).
LineSimCamera camera(const std::string& name, const CameraIntrinsics& K, Eigen::Vector3d at,
                     double yaw_deg, double pitch_deg) {
  const double deg = M_PI / 180;
  Pose T = Pose::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw_deg * deg, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(pitch_deg * deg, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = at;
  return {name, K, T};
}

BarTargetConfig bar(int points, double spacing, double diameter, std::vector<int> markers,
                    double marker_diameter) {
  BarTargetConfig b;
  b.num_points = points, b.spacing_mm = spacing, b.diameter_mm = diameter;
  b.marker_ids = std::move(markers), b.marker_diameter_mm = marker_diameter;
  b.camera_ranges.clear();  // every camera uses every point: the ids from the markers
  return b;
}

LineSimConfig common(std::uint64_t seed) {
  LineSimConfig c;
  c.evaluation_placements = 0;
  c.free.enabled = true;
  c.render = true;
  c.seed = seed;
  c.render_options = RenderOptions{4, 0.8, 2.0, 8, seed, 0, 0};
  c.clutter_discs = 6;
  return c;
}

// The mistakes both methods share (session_mistakes.hpp), in LineMistake's order; Own: the
// bar's spacing.
constexpr SharedMistake kShared[] = {SharedMistake::None, SharedMistake::Own,
                                     SharedMistake::SwappedIntrinsics, SharedMistake::SwappedImages,
                                     SharedMistake::FocalLength};
SharedMistake shared(LineMistake m) { return kShared[static_cast<size_t>(m)]; }

}  // namespace

const char* lineMistakeName(LineMistake m) {
  switch (m) {
    case LineMistake::Spacing:
      return "spacing typed 2 % off (diameters right)";
    case LineMistake::SwappedIntrinsics:
      return "intrinsics files of two cameras swapped";
    case LineMistake::SwappedImages:
      return "two images swapped within a placement";
    case LineMistake::FocalLength:
      return "one camera's focal length 2 % off";
    default:
      return "correct";
  }
}

namespace {

LineMistakeRig threeCameras(std::uint64_t seed) {
  LineMistakeRig r;
  r.name = "three-cameras";
  LineSimConfig& c = r.config = common(seed);
  c.target = bar(17, 20, 6, {0, 4, 16}, 10);
  c.cameras = {camera("left", lens(1280, 960, 2600, 652, 471, -0.08), {0, 0, 0}, 0, 0),
               camera("mid", lens(1280, 960, 2750, 627, 490, -0.12), {320, -40, 30}, -13, 1.5),
               camera("right", lens(1024, 768, 2100, 518, 380, -0.05), {-380, 30, -20}, 16, -1)};
  c.placements = 10;
  c.free.min_distance_mm = 1100, c.free.max_distance_mm = 1300;
  c.free.max_offset_mm = 40, c.free.max_image_turn_deg = 10, c.free.max_depth_tilt_deg = 12;
  c.free.max_roll_deg = 25;
  r.swap = {"left", "mid"};
  r.swap_placement = 2;  // drawn for left and mid (placements alternate over the pairs)
  r.focal_camera = "right";
  r.typed_spacing_mm = 20.4;
  return r;
}

LineMistakeRig widePair(std::uint64_t seed) {
  LineMistakeRig r;
  r.name = "wide-pair";
  LineSimConfig& c = r.config = common(seed);
  c.target = bar(25, 14, 6, {0, 3, 24}, 9.5);
  c.cameras = {camera("near", lens(1024, 768, 2200, 505, 392, -0.1), {0, 0, 0}, 0, 0),
               camera("far", lens(1024, 768, 2300, 520, 377, -0.07), {600, 20, 60}, -22, 2)};
  c.placements = 8;
  c.free.min_distance_mm = 1250, c.free.max_distance_mm = 1400;
  c.free.max_offset_mm = 50, c.free.max_image_turn_deg = 12, c.free.max_depth_tilt_deg = 15;
  c.free.max_roll_deg = 35;
  r.swap = {"near", "far"};
  r.swap_placement = 1;
  r.focal_camera = "near";  // the base camera
  r.typed_spacing_mm = 13.72;
  return r;
}

}  // namespace

std::vector<LineMistakeRig> unlikeLineRigs(std::uint64_t seed) {
  return {threeCameras(seed), widePair(seed)};
}

SessionTolerances goodLineTolerances() {
  SessionTolerances t = goodCalibrationTolerances();
  t.bar_scale_sigma = 1e-4;
  return t;
}

Session writeLineMistakeSession(const std::filesystem::path& dir, const std::string& name,
                                const LineMistakeRig& rig, LineMistake mistake) {
  const auto base = dir / "base";
  if (!std::filesystem::exists(base / kSessionFile)) {
    std::filesystem::remove_all(base);
    writeSimulatedLineSession(base, rig.config);
  }
  Session s = copyForMistake(dir, name, goodLineTolerances());
  makeSharedMistake(s, shared(mistake), rig);
  if (mistake == LineMistake::Spacing) s.bar.spacing_mm = rig.typed_spacing_mm;
  saveSession(s);
  return loadSession(s.dir);
}

bool lineGateNamedRight(const LineMistakeRig& rig, LineMistake m, const ModelFitGate& g,
                        std::string* why) {
  if (const auto shared_ok = sharedNamedRight(g, shared(m), rig, why)) return *shared_ok;
  // The spacing.
  const std::string named = g.pass || g.findings.empty() ? "" : g.findings.front().what;
  if (named == "bar spacing") return true;
  if (why) *why = named.empty() ? "passed" : "named " + named;
  return false;
}

}  // namespace spancal
