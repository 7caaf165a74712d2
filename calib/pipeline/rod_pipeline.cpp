#include "calib/pipeline/rod_pipeline.hpp"

#include <algorithm>
#include <cmath>

#include "calib/core/error.hpp"
#include "calib/core/parallel.hpp"
#include "calib/optim/pose_refinement.hpp"

namespace spancal {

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

CircleObservations observationsOf(const CircleGridDetection& d) {
  CircleObservations obs;
  obs.reserve(d.circles.size());
  for (const auto& c : d.circles) obs.push_back({c.id, c.centre_px, c.centre_sigma_px, c.area_px});
  return obs;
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

int groupIndex(const Session& s, const std::string& name) {
  for (size_t g = 0; g < s.rod.groups.size(); ++g)
    if (s.rod.groups[g].name == name) return static_cast<int>(g);
  throw InputError(s.dir.string() + ": unknown rod group '" + name + "'");
}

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

void requireEveryCameraDetected(const Session& s,
                                const std::vector<ViewDetectionReport>& detections,
                                const std::string& what) {
  for (const auto& cam : s.cameras) {
    const bool any = std::any_of(detections.begin(), detections.end(),
                                 [&](const auto& r) { return r.camera == cam.name && r.found; });
    if (any) continue;
    std::string why;
    for (const auto& r : detections)
      if (r.camera == cam.name)
        why +=
            "\n  placement " + std::to_string(r.placement + 1) + " (" + r.image + "): " + r.reason;
    throw SolveError("camera '" + cam.name + "': " + what + " was not found in any of its views" +
                     (why.empty() ? std::string(" (it has no views)") : why));
  }
}

RodPipelineResult solveRodSession(const Session& s, const RodPipelineOptions& options) {
  RodPipelineResult out;
  out.input = rodInputFromSession(s);
  const CircleGridTarget target(s.grid);
  // Every view is read and detected on its own (a 16-camera session: 160 PNG decodes and
  // detections, ~20 % of the whole solve's CPU), on the solve's threads; each fills its slot and
  // the slots are taken in session order, so the result is that of the one-thread loop.
  std::vector<std::pair<const SessionPlacement*, const SessionView*>> views;
  for (const auto& placement : s.placements)
    for (const auto& view : placement.views) views.emplace_back(&placement, &view);
  std::vector<ViewDetectionReport> reports(views.size());
  std::vector<CircleObservations> found(views.size());
  parallelFor(views.size(), options.solver.threads, [&](size_t i) {
    const auto& [placement, view] = views[i];
    const cv::Mat image = loadViewImage(s, *view);
    CircleGridDetectorOptions det = options.detector;
    det.camera = s.camera(view->camera).intrinsics;
    const CircleGridDetection d = detectCircleGrid(image, target, det);
    ViewDetectionReport& rep = reports[i];
    rep.placement = placement->index;
    rep.camera = view->camera;
    rep.image = view->image.string();
    rep.found = d.found();
    rep.reason = d.reason;
    rep.circles = static_cast<int>(d.circles.size());
    if (d.found()) {
      std::vector<double> sig;
      for (const auto& c : d.circles) sig.push_back(c.centre_sigma_px);
      std::nth_element(sig.begin(), sig.begin() + static_cast<long>(sig.size() / 2), sig.end());
      rep.centre_sigma_px = sig.empty() ? 0 : sig[sig.size() / 2];
      found[i] = observationsOf(d);
    }
  });
  for (size_t i = 0; i < views.size(); ++i) {
    if (reports[i].found)
      out.input.views.push_back({views[i].first->index, views[i].second->camera,
                                 groupIndex(s, views[i].second->group), std::move(found[i])});
    out.detections.push_back(std::move(reports[i]));
  }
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
