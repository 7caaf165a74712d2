#include "bench/support/rod_views.hpp"

#include <Eigen/Geometry>

#include "bench/support/disc_truth.hpp"

namespace spancal::study {

RodView rodView(const RodSimulation& sim, const TargetView& v) {
  RodView r;
  while (sim.input.cameras[r.camera].name != v.camera) ++r.camera;
  r.group = v.group >= 0 ? v.group : sim.input.rod.camera_group.at(v.camera);
  r.T_cam_target = sim.truth.T_base_cam[r.camera].inverse() * sim.truth.T_base_rod.at(v.placement) *
                   Pose(Eigen::Translation3d(sim.input.rod.offset(r.group)));
  return r;
}

CircleGridDetection renderAndDetectRodView(const RodSimulation& sim, const CircleGridTarget& target,
                                           const PlanarScene& scene, const TargetView& v,
                                           const RodView& where, std::uint64_t session_seed,
                                           RenderOptions ro) {
  const CameraIntrinsics& K = sim.input.cameras[where.camera].intrinsics;
  ro.seed = session_seed * 7919u + static_cast<std::uint64_t>(v.placement) * 13u + where.camera;
  CircleGridDetectorOptions dopt;
  dopt.camera = K;
  return detectCircleGrid(render(K, where.T_cam_target, scene, ro), target, dopt);
}

Eigen::Vector2d trueCentroid(const CameraIntrinsics& K, const Pose& T_cam_target,
                             const TargetCircle& c) {
  return trueDiscCentroid(K, T_cam_target, c.centre_target.x(), c.centre_target.y(), c.diameter_mm);
}

}  // namespace spancal::study
