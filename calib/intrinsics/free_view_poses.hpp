#pragma once
// Plate poses for free views (issue 24): the target held freely in front of one camera so that
// its intrinsics become observable (Zhang 2000, §3 and §5: the views must not be parallel —
// tilted about both image axes — and the image, corners and edges included, must be covered so
// that distortion and the principal point are seen; a spread of distances separates focal length
// from the plate's distance). The renderer-driven tests, the demo rig and the studies place free
// views with this; the service's shot guidance (daemon/spancald/placement_guidance.hpp) asks the
// operator for the same.
#include <cstdint>
#include <vector>

#include "calib/core/camera.hpp"
#include "calib/core/pose.hpp"
#include "calib/target/circle_grid_target.hpp"

namespace spancal {

struct FreeViewPoseOptions {
  double min_tilt_deg = 30, max_tilt_deg = 45;  // about an axis in the plate's plane
  double fill = 0.45;    // the plate's circles span this fraction of the image's smaller side
  double reach = 0.55;   // how far towards a corner the plate's centre goes (of the half-size)
  double margin_px = 4;  // every circle stays this far inside the image
  // The plate's normal within this of the ray to its centre: the service's guidance refuses a
  // view turned more than 50° from facing the camera (guidance::GuidanceLimits).
  double max_obliquity_deg = 48;
  std::uint64_t seed = 1;  // a small jitter of position, tilt and distance
};

// Free view k's place in the schedule (0-based): where its plate's centre goes in the image
// (cell_x, cell_y in {-1, 0, 1}: left/top, middle, right/bottom), the direction of the axis it
// is tilted about (degrees from the image's x axis, in the plate's plane) and its distance
// relative to the working distance. freeViewPoses() renders it, the service's prompts ask for it.
struct FreeViewStep {
  int cell_x = 0, cell_y = 0;
  double tilt_axis_deg = 0;
  double distance_factor = 1;
};
FreeViewStep freeViewStep(int k);

// `n` poses T_cam_target, in order: the plate's centre at each corner, each edge's middle and
// the centre of the image in turn; tilted 30-45° about an axis that turns 135° from one view to
// the next (image x, the diagonals, image y, both signs); at 0.8, 1 and 1.25 times the distance
// at which it fills `fill` of the image. Each pose keeps every circle inside the image and its
// obliquity within max_obliquity_deg: the tilt's sense is turned towards the camera where needed,
// and a view that would leave the image is moved towards the centre (then away from the camera).
// Throws std::invalid_argument for n < 0.
std::vector<Pose> freeViewPoses(const CameraIntrinsics& camera, const CircleGridTarget& target,
                                int n, const FreeViewPoseOptions& options = {});

// Every circle of `target` (its whole disc) inside the image at `T_cam_target`, `margin_px` in.
bool plateInImage(const CameraIntrinsics& camera, const CircleGridTarget& target,
                  const Pose& T_cam_target, double margin_px);

}  // namespace spancal
