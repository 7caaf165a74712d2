#include "calib/sim/rod_mistakes.hpp"

#include "calib/sim/rod_session.hpp"

namespace spancal {

namespace {

CameraIntrinsics lens(int width, int height, double f, double cx, double cy, double k1, double p1,
                      double p2) {
  CameraIntrinsics c;
  c.width = width, c.height = height;
  c.fx = f, c.fy = f * 0.9998, c.cx = cx, c.cy = cy;
  c.dist.k1 = k1, c.dist.p1 = p1, c.dist.p2 = p2;
  return c;
}

RodRigCameraSpec camera(const std::string& name, const CameraIntrinsics& K, int group, double d,
                        Eigen::Vector2d off, Eigen::Vector3d rot_deg) {
  return {name, K, group, d, off, rot_deg};
}

// The mistakes both methods share (session_mistakes.hpp), in RodMistake's order; Own: the
// plate's pitch and the rod's offsets.
constexpr SharedMistake kShared[] = {
    SharedMistake::None,          SharedMistake::Own,         SharedMistake::SwappedIntrinsics,
    SharedMistake::SwappedImages, SharedMistake::FocalLength, SharedMistake::Own};
SharedMistake shared(RodMistake m) { return kShared[static_cast<size_t>(m)]; }

}  // namespace

const char* rodMistakeName(RodMistake m) {
  // In the enum's order.
  static constexpr const char* kNames[] = {"correct",
                                           "pitch typed wrong (diameters right)",
                                           "intrinsics files of two cameras swapped",
                                           "two images swapped within a placement",
                                           "one camera's focal length 2 % off",
                                           "rod offset typo"};
  return kNames[static_cast<size_t>(m)];
}

std::vector<RodMistakeRig> unlikeRodRigs(std::uint64_t seed) {
  std::vector<RodMistakeRig> rigs;
  {
    RodMistakeRig r;
    r.name = "three-cameras";
    RodRigSpec& s = r.spec;
    s.target.cols = 9, s.target.rows = 7;
    s.target.pitch_x_mm = s.target.pitch_y_mm = 40;
    s.target.large_diameter_mm = 40, s.target.normal_diameter_mm = 20;
    s.target.small_diameter_mm = 10, s.target.plate_margin_mm = 30;
    s.group_offsets_mm = {0, 1500, 3300};
    s.cameras = {camera("left", lens(960, 720, 1150, 470, 365, -0.05, 0.002, -0.001), 0, 900,
                        {10, -20}, {2, -4, 1}),
                 camera("mid", lens(960, 720, 1210, 488, 352, -0.09, -0.001, 0.0015), 1, 1000,
                        {-25, 15}, {-5, 6, 0}),
                 camera("right", lens(800, 600, 900, 405, 296, -0.12, 0.001, 0), 2, 750, {5, 10},
                        {8, 2, -3})};
    s.roll_deg = {0, 12, 24, 36};
    s.tilt_max_deg = 2, s.shift_max_mm = 25, s.seed = seed;
    r.swap = {"left", "mid"};
    r.swap_placement = 2;
    r.focal_camera = "right";
    r.typo_group = 1, r.typo_offset_mm = 1050;  // 1500 with a digit lost
    r.typed_pitch_mm = 39;
    rigs.push_back(r);
  }
  {
    RodMistakeRig r;
    r.name = "rod-along-y";
    RodRigSpec& s = r.spec;
    s.direction_target = Eigen::Vector3d::UnitY();
    s.group_offsets_mm = {400, 2650};
    s.cameras = {camera("upper", lens(1024, 768, 1400, 515, 380, -0.06, 0.0015, 0), 0, 1200,
                        {-30, 20}, {4, 3, -2}),
                 camera("lower", lens(1024, 768, 1330, 500, 392, -0.1, 0, 0.003), 1, 1100,
                        {20, -10}, {3, -7, 2})};
    s.roll_deg = {-40, -20, 5, 18};
    s.tilt_max_deg = 1.5, s.shift_max_mm = 30, s.seed = seed;
    r.swap = {"upper", "lower"};
    r.swap_placement = 1;
    r.focal_camera = "upper";                   // the base camera
    r.typo_group = 1, r.typo_offset_mm = 2560;  // 2650 with two digits exchanged
    r.typed_pitch_mm = 59;
    rigs.push_back(r);
  }
  return rigs;
}

SessionTolerances goodCalibrationTolerances() {
  SessionTolerances t;
  t.given = true;
  t.intrinsics_sigma = {0.3, 0.3, 0.3, 0.3, 0, 0.001, 0, 0.0002, 0.0002, 0};
  t.rod_offset_sigma_mm = 0.02;
  t.plate_scale_sigma = 1e-4;
  return t;
}

Session writeRodMistakeSession(const std::filesystem::path& dir, const std::string& name,
                               const RodMistakeRig& rig, RodMistake mistake,
                               const RenderOptions& render_options) {
  const auto base = dir / "base";
  if (!std::filesystem::exists(base / kSessionFile))
    writeSimulatedRodSession(base, simulateRodRig(rig.spec), render_options);
  Session s = copyForMistake(dir, name, goodCalibrationTolerances());
  makeSharedMistake(s, shared(mistake), rig);
  switch (mistake) {
    case RodMistake::Pitch:
      s.grid.pitch_x_mm = s.grid.pitch_y_mm = rig.typed_pitch_mm;
      break;
    case RodMistake::RodOffset:
      s.rod.groups.at(static_cast<size_t>(rig.typo_group)).offset_mm = rig.typo_offset_mm;
      break;
    default:
      break;
  }
  saveSession(s);
  return loadSession(s.dir);
}

bool rodGateNamedRight(const RodMistakeRig& rig, RodMistake m, const ModelFitGate& g,
                       std::string* why) {
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  // Never advice that breaks a correct rod, for a pitch or a focal length.
  if (m == RodMistake::Pitch || m == RodMistake::FocalLength)
    for (const auto& x : g.findings)
      if (x.what.rfind("rod group", 0) == 0) return fail("names " + x.what);
  if (const auto shared_ok = sharedNamedRight(g, shared(m), rig, why)) return *shared_ok;
  if (g.pass || g.findings.empty()) return fail("passed");
  const GateFinding& f = g.findings.front();
  if (m == RodMistake::Pitch) return f.what == "target pitch" || fail("named " + f.what);
  // The rod offset typo.
  if (f.what != "rod group " + std::to_string(rig.typo_group) + " offset")
    return fail("named " + f.what);
  const bool both = f.detail.find("as well with target") != std::string::npos;
  return both == (rig.spec.group_offsets_mm.size() == 2) ||
         fail(both ? "said a plate of another size fits too" : "did not say the plate fits too");
}

}  // namespace spancal
