#pragma once
// Synthetic method-R observations with ground truth, for tests, the accuracy study and the
// benchmarks (no images: circle centres computed from the geometry plus Gaussian noise).
//
// Rig: camera k (0-based) sees the target at rod group k, offset k·W along the target's X axis.
// The base camera's view at the nominal rod attitude is the paper's eq. (7) pose (Wu et al.
// 2018), every other camera's view is eq. (8) turned by a seeded random rotation of up to
// view_jitter_deg and shifted by up to view_jitter_mm; the camera is placed so that it sees
// exactly that view. With 2 cameras and no jitter T_base_cam2 is the paper's eq. (9),
// t ≈ (2447.85, 51.07, 43.65) mm. Intrinsics alternate the paper's Table 1 cameras 1 and 2.
// Placements: placement 0 is the nominal attitude; others roll the rod about its axis (up to
// roll_max_deg), yaw/pitch it about its middle (up to tilt_max_deg) and shift it, accepted only
// when every camera sees at least min_visible circles wholly inside the image.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "calib/core/pose.hpp"
#include "calib/rod/rod_problem.hpp"

namespace spancal {

struct RodSimOptions {
  int cameras = 2;
  int placements = 1;
  uint64_t seed = 1;  // geometry (rig and placements)
  double spacing_mm = 2340;
  double view_jitter_deg = 3, view_jitter_mm = 20;
  double roll_max_deg = 25, tilt_max_deg = 1.0, shift_max_mm = 20;
  int min_visible = 45;  // of 49 circles
};

using RodTruth = RodParameters;

struct RodSimulation {
  RodInput input;  // cameras, target, rod configuration; views without observations
  RodTruth truth;
};

// The rig and placements (views list every camera in every placement, circles empty).
// Throws InputError when no attitude satisfies the visibility rule.
RodSimulation simulateRodRig(const RodSimOptions& options);

// Fills every view's (and free view's) circles from `truth`: each circle wholly inside the image (2
// px margin) is observed at the model's point (area centroid or projected centre) plus N(0,
// noise_px²) per axis, drawn from `noise_seed`.
void simulateRodObservations(RodInput& input, const RodTruth& truth, CentreModel model,
                             double noise_px, uint64_t noise_seed);

// A rig described camera by camera, for sessions unlike simulateRodRig's (issue 24: the gate's
// diagnosis on other rigs): any number of cameras with their own intrinsics (image size, focal
// length), each seeing the target at its own pin group from its own distance and angle, pin
// groups at any offsets along any rod direction, and the roll of every placement about the rod
// given (so its range and sign pattern are the caller's).
struct RodRigCameraSpec {
  std::string name;
  CameraIntrinsics intrinsics;
  int group = 0;
  // The plate in this camera at placement 0 (roll 0): origin at (offset_mm, distance_mm) in the
  // camera frame, turned by view_rotation_deg (a rotation vector, degrees) from facing it.
  double distance_mm = 850;
  Eigen::Vector2d offset_mm = Eigen::Vector2d::Zero();
  Eigen::Vector3d view_rotation_deg = Eigen::Vector3d::Zero();
};

struct RodRigSpec {
  CircleGridTargetConfig target;
  std::vector<double> group_offsets_mm;  // along direction_target
  Eigen::Vector3d direction_target = Eigen::Vector3d::UnitX();
  std::vector<RodRigCameraSpec> cameras;  // the first is the base camera
  std::vector<double> roll_deg;           // one per placement, about the rod
  // Placements after the first are also tilted about the rod's middle (up to tilt_max_deg) and
  // shifted (up to shift_max_mm), drawn from `seed` until every camera sees min_visible circles.
  double tilt_max_deg = 1.0, shift_max_mm = 20;
  uint64_t seed = 1;
  int min_visible = 0;  // 0: every circle of the target
};

// Throws InputError when a placement cannot keep the target in view of every camera.
RodSimulation simulateRodRig(const RodRigSpec& spec);

// Free views of the plate (issue 24): per camera, the plate held freely in front of it. View j
// puts the plate's middle at a point of a 3×3 grid over the image (corners first, then the
// middle, then the edges; jittered), tilts it about both image axes by ±(0.5…1)·tilt_max_deg
// (the four sign pairs in turn) and rolls it by up to ±roll_max_deg about the optical axis, at a
// distance where the plate spans fill_min…fill_max of the image width; a draw is kept only when
// every circle lies wholly inside the image, 12 px clear of its border.
struct FreeViewSimOptions {
  int per_camera = 15;
  double tilt_max_deg = 40, roll_max_deg = 30;
  double fill_min = 0.6, fill_max = 0.9;
  uint64_t seed = 1;
};

// Appends the free views (circles empty) to sim.input.free_views, camera by camera, and their
// poses to sim.truth.T_cam_target_free. Throws InputError when no draw keeps the plate in view.
void simulateFreeViews(RodSimulation& sim, const FreeViewSimOptions& options);

// What a camera's data sheet gives instead of a calibration (issue 24): the focal length from the
// lens and the pixel pitch, `focal_error` off (0.02: 2 %), the centre at the image centre, no
// distortion; the image size of `truth`.
CameraIntrinsics nominalIntrinsics(const CameraIntrinsics& truth, double focal_error);

// The paper's Table 1 intrinsics, camera index 0 or 1 (1282×1026).
CameraIntrinsics paperIntrinsics(int index);

}  // namespace spancal
