#pragma once
// Simulated method-R rigs with ground truth, for tests, studies and the demo.
//
// Geometry: camera k (0-based) sees the target when it sits on rod group k, at offset
// k·W along the rod. The base camera (k = 0) is the base frame. Every camera's view of "its"
// target at the nominal rod attitude is a pose chosen to be well inside the field of view;
// camera k is placed to make it so: T_base_cam_k = T_base_rod0 · Trans(k W x) · T_cam_target_k⁻¹.
// With 2 cameras and no jitter the views are Wu et al. 2018 eqs. (7) and (8), so the camera-2
// pose is close to their eq. (9): t ≈ (2447.9, 51.1, 43.7) mm.
// Placements: the rod at other attitudes — rolled about its own axis (up to ±roll_max_deg),
// yawed/pitched slightly about its middle and shifted a little, each accepted only when every
// camera sees at least min_visible_fraction of the circles wholly inside its image.
#include <cstdint>
#include <string>
#include <vector>

#include "calib/core/camera.hpp"
#include "calib/core/pose.hpp"
#include "calib/target/circle_grid_target.hpp"

namespace spancal {

struct RodRigOptions {
  int cameras = 2;
  int placements = 3;
  uint64_t seed = 1;
  double rod_spacing_mm = 2340;  // W between consecutive pin groups
  double view_jitter_deg = 2.0;  // random rotation added to each nominal view
  double view_jitter_mm = 15.0;  // random shift added to each nominal view
  double roll_max_deg = 20.0;    // rod roll about its own axis between placements
  double tilt_max_deg = 0.4;     // rod yaw / pitch about its middle
  double shift_max_mm = 10.0;    // rod shift between placements
  double min_visible_fraction = 0.95;
  CircleGridTargetConfig target;  // default: the paper's 7x7, 60 mm
};

struct RodRig {
  CircleGridTargetConfig target;
  std::vector<std::string> camera_names;  // cam1, cam2, ...
  std::vector<CameraIntrinsics> intrinsics;
  std::vector<Pose> T_base_cam;          // [0] = identity
  std::vector<double> group_offsets_mm;  // group k at k·W; camera k sees group k
  std::vector<Pose> T_base_rod;          // per placement; rod frame = target at group 0
  Pose T_cam_target(int camera, int placement) const;
};

// Throws InputError for options it cannot satisfy (fewer than 2 cameras, no placement found
// that every camera sees).
RodRig simulateRodRig(const RodRigOptions& options);

// The paper's camera 1 / camera 2 intrinsics (Wu et al. 2018 Table 1, 1282 x 1026).
CameraIntrinsics wuCamera(int index);

}  // namespace spancal
