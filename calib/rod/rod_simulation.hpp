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

// Fills every view's circles from `truth`: each circle wholly inside the image (2 px margin)
// is observed at the model's point (area centroid or projected centre) plus N(0, noise_px²)
// per axis, drawn from `noise_seed`.
void simulateRodObservations(RodInput& input, const RodTruth& truth, CentreModel model,
                             double noise_px, uint64_t noise_seed);

// The paper's Table 1 intrinsics, camera index 0 or 1 (1282×1026).
CameraIntrinsics paperIntrinsics(int index);

}  // namespace spancal
