#pragma once
// Rendering and detecting one view of a simulated method-R session (rod_simulation.hpp), as the
// rendered method-R studies do it: the plate where the truth puts it for the view's camera and
// pin group, a noise seed of its own per view, the real detector.
#include <cstdint>

#include "calib/detect/circle_grid_detector.hpp"
#include "calib/render/render.hpp"
#include "calib/rod/rod_simulation.hpp"

namespace spancal::study {

// Where a view's plate is: the camera's index in sim.input.cameras, the pin group it sat on
// (the view's, else the camera's) and the plate's true pose in that camera.
struct RodView {
  size_t camera = 0;
  int group = 0;
  Pose T_cam_target;
};
RodView rodView(const RodSimulation& sim, const TargetView& v);

// The view rendered with `ro` (its seed replaced by the view's own, from `session_seed`, the
// placement and the camera) and detected with the camera's true intrinsics.
CircleGridDetection renderAndDetectRodView(const RodSimulation& sim, const CircleGridTarget& target,
                                           const PlanarScene& scene, const TargetView& v,
                                           const RodView& where, std::uint64_t session_seed,
                                           RenderOptions ro);

// The true image area centroid of plate circle `c` seen at T_cam_target (disc_projection.hpp).
Eigen::Vector2d trueCentroid(const CameraIntrinsics& K, const Pose& T_cam_target,
                             const TargetCircle& c);

}  // namespace spancal::study
