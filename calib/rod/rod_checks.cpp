#include "calib/rod/rod_checks.hpp"

#include <cmath>
#include <map>

#include "calib/core/error.hpp"
#include "calib/core/parallel.hpp"
#include "calib/optim/pose_refinement.hpp"

namespace spancal {
namespace {

size_t cameraIndex(const RodInput& in, const std::string& name) {
  for (size_t k = 0; k < in.cameras.size(); ++k)
    if (in.cameras[k].name == name) return k;
  throw InputError("method R: unknown camera " + name);
}

}  // namespace

std::vector<ReverseCheckPair> reverseCalculation(const RodInput& in, const RodSolution& sol) {
  const CircleGridTarget target(in.target);
  std::vector<ReverseCheckPair> out;
  const auto& vp = sol.view_poses;
  if (vp.size() != in.views.size())
    throw InputError("reverse calculation: the solution's view poses do not match the input");
  for (size_t a = 0; a < vp.size(); ++a)
    for (size_t b = a + 1; b < vp.size(); ++b) {
      if (vp[a].placement != vp[b].placement || vp[a].group == vp[b].group) continue;
      const Pose Ta =
          sol.extrinsics.cameras[cameraIndex(in, vp[a].camera)].T_base_cam * vp[a].T_cam_target;
      const Pose Tb =
          sol.extrinsics.cameras[cameraIndex(in, vp[b].camera)].T_base_cam * vp[b].T_cam_target;
      ReverseCheckPair r;
      r.placement = vp[a].placement;
      r.camera_a = vp[a].camera;
      r.camera_b = vp[b].camera;
      r.expected_mm = (in.rod.offset(vp[b].group) - in.rod.offset(vp[a].group)).norm();
      double sum = 0, ss = 0;
      for (const auto& oa : in.views[a].circles)
        for (const auto& ob : in.views[b].circles) {
          if (oa.id != ob.id) continue;
          const Eigen::Vector3d X = target.circle(oa.id).centre_target;
          const double d = (Tb * X - Ta * X).norm() - r.expected_mm;
          sum += d;
          ss += d * d;
          r.max_abs_deviation_mm = std::max(r.max_abs_deviation_mm, std::abs(d));
          ++r.points;
        }
      if (r.points == 0) continue;
      r.mean_deviation_mm = sum / r.points;
      r.rms_deviation_mm = std::sqrt(ss / r.points);
      out.push_back(r);
    }
  return out;
}

namespace {

// One placement's leave-one-out: re-adjust without it, then predict each of its views from the
// others. `ssr` gets each prediction's sum of squared residuals, in view order.
LeaveOneOutPlacement leaveOut(const RodInput& in, const RodSolution& full, int p,
                              const std::vector<size_t>& idx, const std::string& base,
                              const RodSolveOptions& opt, LeaveOneOutStart start,
                              std::vector<double>& ssr) {
  LeaveOneOutPlacement lp;
  lp.placement = p;
  if (idx.size() < 2) {
    lp.skipped = "only one view: nothing to predict it from";
    return lp;
  }
  RodInput reduced = in;
  reduced.views.clear();
  for (const auto& v : in.views)
    if (v.placement != p) reduced.views.push_back(v);
  RodSolution rs;
  try {
    rs = start == LeaveOneOutStart::ClosedForm ? solveRodJoint(reduced, opt)
                                               : refineRodJointFrom(reduced, full, opt);
  } catch (const SolveError& e) {
    lp.skipped = std::string("the solve without it fails: ") + e.what();
    return lp;
  }
  std::vector<Pose> T_base_cam;
  for (const auto& c : rs.extrinsics.cameras) T_base_cam.push_back(c.T_base_cam);
  // The prediction uses the inputs as the re-solve refined them (the given ones when exact).
  const RodInput used = refinedRodInput(in, rs.refined);
  for (size_t k = 0; k < rs.extrinsics.cameras.size(); ++k) {
    if (rs.extrinsics.cameras[k].camera == base) continue;
    const auto d = poseDifference(full.extrinsics.cameras[k].T_base_cam, T_base_cam[k]);
    lp.shifts.push_back({rs.extrinsics.cameras[k].camera, d.rotation_arcsec, d.translation_mm});
  }
  const CircleGridTarget target(used.target);
  for (size_t held : idx) {
    const TargetView& v = in.views[held];
    std::vector<TargetView> others;
    for (size_t k : idx)
      if (k != held) others.push_back(in.views[k]);
    // Initial rod pose from the first other view's own step-1 pose.
    const RodViewPose& o = full.view_poses[idx[held == idx[0] ? 1 : 0]];
    const Pose init = T_base_cam[cameraIndex(in, o.camera)] * o.T_cam_target *
                      Pose(Eigen::Translation3d(-in.rod.offset(o.group)));
    for (auto& ov : others)
      if (ov.group < 0) ov.group = in.rod.camera_group.at(ov.camera);
    const Pose T_base_rod = fitRodPose(used, others, T_base_cam, init, opt.centre_model);
    const size_t c = cameraIndex(in, v.camera);
    const int group = full.view_poses[held].group;
    const Pose T =
        T_base_cam[c].inverse() * T_base_rod * Pose(Eigen::Translation3d(used.rod.offset(group)));
    const ViewFit f = viewFit(used.cameras[c].intrinsics, target, v.circles, T, opt.centre_model);
    lp.predictions.push_back({v.camera, f.points, f.rms_px, f.max_px});
    ssr.push_back(f.ssr_px2);
  }
  return lp;
}

}  // namespace

LeaveOneOutReport leaveOnePlacementOut(const RodInput& in, const RodSolution& full,
                                       const RodSolveOptions& options, LeaveOneOutStart start) {
  std::map<int, std::vector<size_t>> by_placement;
  for (size_t k = 0; k < in.views.size(); ++k) by_placement[in.views[k].placement].push_back(k);
  if (by_placement.size() < 2)
    throw SolveError("leave-one-placement-out: needs at least 2 placements, got " +
                     std::to_string(by_placement.size()));
  if (full.view_poses.size() != in.views.size())
    throw InputError("leave-one-placement-out: the solution's view poses do not match the input");
  const std::string base = baseCameraName(in);
  RodSolveOptions opt = options;
  opt.covariance = false;

  // The placements are independent: each job fills its own slot, combined below in placement
  // order exactly as the one-thread loop would (the RMS sums in the same order).
  const std::vector<std::pair<int, std::vector<size_t>>> jobs(by_placement.begin(),
                                                              by_placement.end());
  std::vector<LeaveOneOutPlacement> done(jobs.size());
  std::vector<std::vector<double>> ssr(jobs.size());
  parallelFor(jobs.size(), options.threads, [&](size_t j) {
    try {
      done[j] = leaveOut(in, full, jobs[j].first, jobs[j].second, base, opt, start, ssr[j]);
    } catch (const SolveError&) {
      if (start == LeaveOneOutStart::ClosedForm) throw;
      // A prediction the warm-started extrinsics cannot fit (seen with 2 placements): this
      // placement as the exact re-solve does it. TODO(issue 23): find why.
      ssr[j].clear();
      done[j] = leaveOut(in, full, jobs[j].first, jobs[j].second, base, opt,
                         LeaveOneOutStart::ClosedForm, ssr[j]);
    }
  });

  LeaveOneOutReport rep;
  double ss = 0;
  for (size_t j = 0; j < jobs.size(); ++j) {
    for (const auto& sh : done[j].shifts) {
      rep.max_shift_arcsec = std::max(rep.max_shift_arcsec, sh.rotation_arcsec);
      rep.max_shift_mm = std::max(rep.max_shift_mm, sh.translation_mm);
    }
    for (size_t k = 0; k < done[j].predictions.size(); ++k) {
      ss += ssr[j][k];
      rep.predicted_points += done[j].predictions[k].points;
    }
    rep.placements.push_back(std::move(done[j]));
  }
  rep.prediction_rms_px = rep.predicted_points ? std::sqrt(ss / rep.predicted_points) : 0;
  return rep;
}

}  // namespace spancal
