#pragma once
// Input of method R (Wu et al. 2018): a planar circle target translated along a rod by known
// offsets, seen by cameras without a common field of view.
//
// The rod carries pin groups at known offsets along a direction fixed in the target frame
// (default +X, the paper's set-up: two groups W = 2340 mm apart). A *placement* is one attitude
// of the rod; the target sits in exactly one pose at each group, so
//   T_cam_target(placement, group) = T_cam_base · T_base_rod(placement) · Trans(offset_g · d),
// the rod frame being the target frame at offset 0 (docs/conventions.md). Every camera sees
// the target at one group; a view is what one camera observed in one placement.
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "calib/core/camera.hpp"
#include "calib/core/pose.hpp"
#include "calib/optim/observation.hpp"
#include "calib/target/circle_grid_target.hpp"

namespace spancal {

struct RodConfig {
  std::vector<double> group_offsets_mm = {0.0, 2340.0};         // along direction_target
  Eigen::Vector3d direction_target = Eigen::Vector3d::UnitX();  // unit, target frame
  // Which group each camera sees. Optional: a view may name its group instead; when both
  // are given they must agree.
  std::map<std::string, int> camera_group;

  // Target origin in the rod frame when the target sits on group g, mm.
  Eigen::Vector3d offset(int group) const {
    return group_offsets_mm.at(static_cast<size_t>(group)) * direction_target;
  }
};

// What is known of the accuracy of the inputs (issue 12; session keys in
// docs/session-format.md). Empty or zero: that input is taken as exact.
struct RodUncertainty {
  // Per camera (input order): covariance of its intrinsics (camera.hpp's order).
  std::vector<IntrinsicsCovariance> intrinsics;
  // Per rod group: 1σ of its offset relative to the first group (pin-hole tolerance,
  // temperature), mm. The first group is the rod frame's origin: its entry must be 0.
  std::vector<double> group_offset_sigma_mm;
  // 1σ of the plate's scale (pitch and diameters together, relative: manufacturing,
  // temperature).
  double plate_scale_sigma = 0;

  bool any() const;
};

struct RodInput {
  CircleGridTargetConfig target;
  RodConfig rod;
  std::vector<NamedCamera> cameras;
  std::string base_camera;  // empty: the first camera
  std::vector<TargetView> views;
  // Views of the plate held freely in front of one camera (issue 24). A camera with free views
  // has its intrinsics estimated in the joint adjustment (about the given values when they have
  // a stated 1σ; otherwise from the free views alone, the given values being only a start).
  std::vector<FreeView> free_views;
  RodUncertainty uncertainty;
};

// The unknowns of method R: T_base_cam per camera (input order; the base camera's is the
// identity) and T_base_rod per placement. Used for ground truth and initial values.
struct RodParameters {
  std::vector<Pose> T_base_cam;
  std::map<int, Pose> T_base_rod;
  std::vector<Pose> T_cam_target_free;  // per free view (RodInput::free_views order)
};

// Checks the input and resolves groups. Throws SolveError (or InputError for a malformed
// configuration) naming the camera / placement: a camera with no views, fewer than 4 circles
// in a view, unknown circle ids, non-finite data, a camera seen twice in one placement, a
// group out of range, a camera not connected to the base through shared placements.
// Returns the views with every group resolved.
std::vector<TargetView> validateRodInput(const RodInput& input);

// Whether the joint adjustment estimates camera k's intrinsics without a prior: it has free
// views and its intrinsics carry no stated 1σ (the given values are then only a start).
bool estimatesIntrinsicsFreely(const RodInput& input, size_t k);
// Free views a camera needs for that: its start is a calibration from them alone.
inline constexpr int kMinFreeViews = 3;

// Name of the base camera (input.base_camera or the first camera).
std::string baseCameraName(const RodInput& input);

}  // namespace spancal
