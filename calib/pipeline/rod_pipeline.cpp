#include "calib/pipeline/rod_pipeline.hpp"

#include <algorithm>
#include <cmath>

#include "calib/core/error.hpp"
#include "calib/geometry/planar_pose.hpp"
#include "calib/optim/pose_refinement.hpp"

namespace spancal {

namespace {

// Method R's detector: the circle grid, built once. The image must be the size the intrinsics
// were calibrated for; a mismatch is a refusal that names both sizes.
class GridViewDetector final : public ViewDetector {
 public:
  explicit GridViewDetector(const CircleGridTargetConfig& grid) : target_(grid) {}

  ViewDetection detect(const std::string& /*camera*/, const CameraIntrinsics& intrinsics,
                       const cv::Mat& image) const override {
    ViewDetection v;
    if (const auto why = imageSizeMismatch(intrinsics, image)) {
      v.reason = *why;
      return v;
    }
    CircleGridDetectorOptions opt;
    opt.camera = intrinsics;
    try {
      const CircleGridDetection d = detectCircleGrid(image, target_, opt);
      v.found = d.found();
      for (const auto& c : d.circles)
        v.circles.push_back({c.id, c.centre_px, c.centre_sigma_px, c.area_px});
      // The detector's reason names the target already ("target absent: …").
      if (!v.found) v.reason = d.reason.empty() ? "target not found" : d.reason;
      if (v.found && d.circles.size() >= 4) v.T_cam_target = plateAttitude(intrinsics, d);
    } catch (const InputError& e) {
      v.reason = e.what();
    }
    return v;
  }

 private:
  // The plate's pose from the homography of the detected centres; none for a degenerate one
  // (the solve refines every pose itself and reports such a view).
  std::optional<Pose> plateAttitude(const CameraIntrinsics& intrinsics,
                                    const CircleGridDetection& d) const {
    std::vector<Eigen::Vector2d> plane, image_px;
    for (const auto& c : d.circles) {
      plane.push_back(target_.circle(c.id).centre_target.head<2>());
      image_px.push_back(c.centre_px);
    }
    try {
      return planarPoseInitial(intrinsics, plane, image_px);
    } catch (const SolveError&) {
      return std::nullopt;
    }
  }

  CircleGridTarget target_;
};

}  // namespace

RodInput rodInputFromSession(const Session& s) {
  if (s.method != Method::R)
    throw InputError(s.dir.string() + ": session is for method " + methodName(s.method) +
                     ", not R");
  RodInput in;
  in.target = s.grid;
  in.base_camera = s.base_camera;
  for (const auto& c : s.cameras) in.cameras.push_back({c.name, c.intrinsics});
  in.rod.direction_target = s.rod.direction_target;
  in.rod.group_offsets_mm.clear();
  for (size_t g = 0; g < s.rod.groups.size(); ++g) {
    in.rod.group_offsets_mm.push_back(s.rod.groups[g].offset_mm);
    for (const auto& cam : s.rod.groups[g].cameras) in.rod.camera_group[cam] = static_cast<int>(g);
  }
  in.uncertainty = rodUncertaintyOf(s, in);
  return in;
}

RodUncertainty rodUncertaintyOf(const Session& s, RodInput& in) {
  RodUncertainty u;
  const SessionTolerances& t = s.tolerances;
  bool any_intrinsics = false;
  for (const auto& c : s.cameras) {
    IntrinsicsCovariance C = IntrinsicsCovariance::Zero();
    if (c.intrinsics_covariance) {
      C = *c.intrinsics_covariance;
    } else {
      for (int i = 0; i < 10; ++i)
        C(i, i) =
            t.intrinsics_sigma[static_cast<size_t>(i)] * t.intrinsics_sigma[static_cast<size_t>(i)];
    }
    any_intrinsics = any_intrinsics || C.diagonal().maxCoeff() > 0;
    u.intrinsics.push_back(C);
  }
  if (!any_intrinsics) u.intrinsics.clear();
  if (!t.given) return u;
  // Temperature: the nominal lengths at the measured temperature, its 1σ into theirs.
  const double dT = t.temperature_difference_k, sT = t.temperature_sigma_k;
  for (double& o : in.rod.group_offsets_mm) o *= 1 + t.rod_expansion_per_k * dT;
  CircleGridTargetConfig& g = in.target;
  for (double* v : {&g.pitch_x_mm, &g.pitch_y_mm, &g.large_diameter_mm, &g.normal_diameter_mm,
                    &g.small_diameter_mm, &g.plate_margin_mm})
    *v *= 1 + t.plate_expansion_per_k * dT;
  u.group_offset_sigma_mm.assign(in.rod.group_offsets_mm.size(), 0);
  for (size_t k = 1; k < in.rod.group_offsets_mm.size(); ++k) {
    const double thermal = std::abs(in.rod.group_offsets_mm[k] - in.rod.group_offsets_mm[0]) *
                           t.rod_expansion_per_k * sT;
    u.group_offset_sigma_mm[k] = std::hypot(t.rod_offset_sigma_mm, thermal);
  }
  u.plate_scale_sigma = std::hypot(t.plate_scale_sigma, t.plate_expansion_per_k * sT);
  return u;
}

namespace {

// The paper's reverse calculation with the inputs as the joint adjustment left them: each view's
// own plate pose re-fitted with the refined intrinsics and plate scale (the step-1 poses were
// fitted with the given ones), the distances against the refined rod offsets. With the given
// inputs the reverse calculation tests the refined extrinsics against intrinsics they do not
// belong to (issue 19: 0.0002 mm became 0.0555 mm).
std::vector<ReverseCheckPair> refinedReverseCalculation(const RodInput& given,
                                                        const RodSolution& joint,
                                                        CentreModel model) {
  const RodInput in = refinedRodInput(given, joint.refined);
  RodSolution sol = joint;
  const CircleGridTarget target(in.target);
  TargetPoseOptions po;
  po.centre_model = model;
  for (size_t i = 0; i < sol.view_poses.size() && i < in.views.size(); ++i) {
    RodViewPose& vp = sol.view_poses[i];
    for (const auto& c : in.cameras)
      if (c.name == vp.camera)
        vp.T_cam_target =
            refineTargetPose(
                c.intrinsics, target, in.views[i].circles, vp.T_cam_target, po,
                "camera '" + vp.camera + "' placement " + std::to_string(vp.placement + 1))
                .T_cam_target;
  }
  return reverseCalculation(in, sol);
}

}  // namespace

std::unique_ptr<ViewDetector> makeGridViewDetector(const CircleGridTargetConfig& grid) {
  return std::make_unique<GridViewDetector>(grid);
}

RodPipelineResult solveRodSession(const Session& s, const RodPipelineOptions& options) {
  requirePlacements(s);  // before reading any image
  return solveRodSession(
      s, detectSession(s, GridViewDetector(s.grid), sessionCameraModels(s), options.solver.threads),
      options);
}

RodPipelineResult solveRodSession(const Session& s, const SessionDetections& detections,
                                  const RodPipelineOptions& options) {
  requirePlacements(s);
  requireDetectionsOf(s, detections);
  RodPipelineResult out;
  out.input = rodInputFromSession(s);
  out.input.views = targetViewsOf(s, detections);
  out.input.free_views = freeViewsOf(detections);
  out.detections = detections;
  // A camera whose every view was refused cannot be calibrated: say which views and why.
  requireEveryCameraDetected(s, out.detections, "the target");
  out.closed_form = solveRodClosedForm(out.input, options.solver);
  out.joint = refineRodJoint(out.input, out.closed_form, options.solver);
  out.reverse = refinedReverseCalculation(out.input, out.joint, options.solver.centre_model);
  out.gate = checkRodModelFit(out.input, out.joint);
  if (options.leave_one_out && s.placements.size() >= 2)
    out.leave_one_out = leaveOnePlacementOut(out.input, out.joint, options.solver);
  return out;
}

}  // namespace spancal
