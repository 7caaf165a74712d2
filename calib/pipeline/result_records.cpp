#include "calib/pipeline/result_records.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "calib/core/error.hpp"
#include "calib/core/residual_scale.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "calib/line/line_bundle.hpp"
#include "calib/line/line_map.hpp"
#include "calib/optim/pose_refinement.hpp"
#include "calib/report/svg.hpp"

namespace spancal {

namespace {

std::string f(double v, int d) { return report::num(v, d); }

// The camera model the extrinsics were solved with: the solver's (refined or as given); a
// solution that carries none was solved with the session's.
CameraIntrinsics modelOf(const CameraExtrinsics& c, const SessionCamera& given) {
  return c.intrinsics.fx > 0 && c.intrinsics.width > 0 ? c.intrinsics : given.intrinsics;
}

// What every record holds whatever the method: the session, the inputs, the solution (each
// camera with its model and residual scale) and the views as the detector left them.
ResultRecord recordBase(const Session& s, const SessionDetections& detections,
                        const ExtrinsicsSolution& solution, bool leave_one_out) {
  ResultRecord r;
  r.written_by = writtenBy();
  r.created = utcNowIso8601();
  r.session_id = s.id;
  // A session solved from memory (tests) has no file to fingerprint: its record never matches.
  r.session_fingerprint = std::filesystem::exists(s.dir / kSessionFile)
                              ? sessionFingerprint(s)
                              : "none: session.json was not on disk";
  r.method = s.method;
  r.leave_one_out_requested = leave_one_out;
  const SessionTolerances& t = s.tolerances;
  for (const auto& c : s.cameras) {
    RecordInputCamera ic;
    ic.name = c.name;
    ic.intrinsics_file = c.intrinsics_file.string();
    ic.intrinsics = c.intrinsics;
    if (c.intrinsics_covariance) {
      ic.covariance_source = "file";
      ic.covariance = *c.intrinsics_covariance;
    } else if (*std::max_element(t.intrinsics_sigma.begin(), t.intrinsics_sigma.end()) > 0) {
      ic.covariance_source = "tolerances";
      for (int i = 0; i < 10; ++i)
        ic.covariance(i, i) =
            t.intrinsics_sigma[static_cast<size_t>(i)] * t.intrinsics_sigma[static_cast<size_t>(i)];
    }
    for (const auto& d : detections)
      ic.free_views += d.isFreeView() && d.detection.found && d.camera == c.name;
    r.inputs.push_back(ic);
  }
  r.session_inputs = sessionToJson(s);
  r.session_inputs.erase("placements");  // the views below say what was seen
  r.session_inputs.erase("free_views");  // and the free views below
  r.solution = solution;
  setCameraResidualScales(r.solution);
  for (auto& c : r.solution.cameras) c.intrinsics = modelOf(c, s.camera(c.camera));
  for (const auto& d : detections) {
    if (d.isFreeView()) {
      r.free_views.push_back({d.free_view, d.camera, d.image, d.detection.found, d.detection.reason,
                              static_cast<int>(d.detection.circles.size())});
      continue;
    }
    r.views.push_back({d.placement,
                       d.camera,
                       d.image,
                       d.detection.found,
                       d.detection.reason,
                       static_cast<int>(d.detection.circles.size()),
                       d.detection.found ? medianCentreSigmaPx(d.detection.circles) : 0,
                       false,
                       {},
                       std::nullopt,
                       -1});
  }
  return r;
}

RecordView& viewOf(ResultRecord& r, int placement, const std::string& camera) {
  for (auto& v : r.views)
    if (v.placement == placement && v.camera == camera) return v;
  throw InputError("result record: no detection of camera '" + camera + "' in placement " +
                   std::to_string(placement + 1));
}

}  // namespace

std::vector<TargetView> completedBarViews(const BarTarget& target,
                                          const std::vector<NamedCamera>& cameras,
                                          const std::vector<TargetView>& views, int extend,
                                          int* added) {
  std::map<std::string, const CameraIntrinsics*> K_of;
  for (const auto& c : cameras) K_of[c.name] = &c.intrinsics;
  std::vector<TargetView> out;
  for (const auto& v : views) {
    out.push_back(v);
    if (v.circles.size() < 3) continue;
    const CameraIntrinsics& K = *K_of.at(v.camera);
    std::vector<double> pos;
    std::vector<Eigen::Vector2d> xn;
    int lo = target.size(), hi = -1;
    std::set<int> seen;
    for (const auto& p : v.circles) {
      pos.push_back(target.position(p.id));
      xn.push_back(K.pixelToNormalised(p.centre_px));
      lo = std::min(lo, p.id);
      hi = std::max(hi, p.id);
      seen.insert(p.id);
    }
    const LineImageMap map = fitLineMap(CompletionMethod::AllPointFit, pos, xn);
    for (int id = std::max(0, lo - extend); id <= std::min(target.size() - 1, hi + extend); ++id) {
      if (seen.count(id)) continue;
      out.back().circles.push_back({id, K.normalisedToPixel(map(target.position(id)))});
      if (added) ++*added;
    }
  }
  return out;
}

ResultRecord rodResultRecord(const Session& s, const RodPipelineResult& res, bool leave_one_out,
                             CentreModel model) {
  const RodSolution& sol = res.joint;
  ResultRecord r = recordBase(s, res.detections, sol.extrinsics, leave_one_out);
  r.joint_covariance = sol.joint_covariance;
  r.projected_centre_model = model == CentreModel::ProjectedCentre;
  // The problem as the adjustment left it: what its residuals were computed with.
  const RodInput in = refinedRodInput(res.input, sol.refined);
  const RodRefinedInputs& ref = sol.refined;
  r.refined = {ref.plate_scale,        ref.plate_scale_shift_sigma, ref.group_offsets_mm,
               ref.offset_shift_sigma, ref.residual_sigma_px,       ref.passes};
  const CircleGridTarget target(in.target);
  std::map<std::string, size_t> cam_index;
  for (size_t k = 0; k < in.cameras.size(); ++k) cam_index[in.cameras[k].name] = k;
  const auto& cfg = in.target;
  const double hx = 0.5 * (cfg.cols - 1) * cfg.pitch_x_mm + cfg.plate_margin_mm;
  const double hy = 0.5 * (cfg.rows - 1) * cfg.pitch_y_mm + cfg.plate_margin_mm;
  for (const auto& v : validateRodInput(in)) {
    const size_t k = cam_index.at(v.camera);
    const CameraIntrinsics& K = in.cameras[k].intrinsics;
    const Pose T_cam_target = sol.parameters.T_base_cam[k].inverse() *
                              sol.parameters.T_base_rod.at(v.placement) *
                              Eigen::Translation3d(in.rod.offset(v.group));
    RecordView& rv = viewOf(r, v.placement, v.camera);
    rv.fitted = true;
    rv.T_cam_target = T_cam_target;
    for (const auto& ob : v.circles)
      rv.points.push_back(
          {ob.id, ob.centre_px,
           predictCircleCentre(K, target.circle(ob.id), T_cam_target, model) - ob.centre_px});
    // The plate at this group, in the base frame.
    const Pose T_base_target = sol.parameters.T_base_cam[k] * T_cam_target;
    RecordOutline out{v.placement, {}, true};
    for (const auto& [x, y] : {std::pair{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}})
      out.points_base.push_back(T_base_target * Eigen::Vector3d(x, y, 0));
    r.targets.push_back(out);
  }
  // Leave-one-placement-out.
  const LeaveOneOutReport& l = res.leave_one_out;
  RecordLeaveOneOut& rl = r.leave_one_out;
  rl.run = !l.placements.empty();
  rl.prediction_rms_px = l.prediction_rms_px;
  double ss = 0;
  int n = 0;
  for (const auto& c : r.solution.cameras) {
    ss += c.rms_px * c.rms_px * c.points;
    n += c.points;
  }
  rl.fitted_rms_px = n > 0 ? std::sqrt(ss / n) : 0;
  rl.max_shift_arcsec = l.max_shift_arcsec;
  rl.max_shift_mm = l.max_shift_mm;
  for (const auto& lp : l.placements) {
    RecordLeaveOneOut::Placement p{lp.placement, lp.skipped.empty(), lp.skipped, 0, 0, 0};
    if (!lp.skipped.empty()) ++rl.skipped;
    double pss = 0;
    int pn = 0;
    for (const auto& pr : lp.predictions) {
      pss += pr.rms_px * pr.rms_px * pr.points;
      pn += pr.points;
      for (auto& v : r.views)
        if (v.placement == lp.placement && v.camera == pr.camera) v.loo_rms_px = pr.rms_px;
    }
    p.rms_px = pn > 0 ? std::sqrt(pss / pn) : 0;
    for (const auto& sh : lp.shifts) {
      p.shift_arcsec = std::max(p.shift_arcsec, sh.rotation_arcsec);
      p.shift_mm = std::max(p.shift_mm, sh.translation_mm);
    }
    rl.placements.push_back(p);
  }
  if (!rl.run) r.notes.push_back("leave-one-placement-out not run (needs 2 or more placements)");
  // The model-fit gate.
  r.model_fit = {true,
                 res.gate.pass,
                 res.gate.pass ? "" : res.gate.message(),
                 res.gate.sigma0_px,
                 res.gate.predicted_sigma_px,
                 {}};
  for (const auto& c : res.gate.cameras)
    r.model_fit.cameras.push_back({c.camera, c.sigma0_px, c.chi2_ratio, c.size_error});
  // The paper's reverse calculation (rod_pipeline.cpp computes it with the refined inputs).
  RecordCheckTable& t = r.method_check;
  t.title = "Reverse calculation (Wu et al. 2018, sec. 4.3)";
  t.explanation =
      "Every circle seen at two pin groups is reconstructed in the base frame from each camera's "
      "own target pose and its extrinsics; the distance between the two reconstructions should "
      "equal the rod offset. With one placement and the closed form this is zero by "
      "construction; here it uses the joint solution over all placements (in-sample), with the "
      "intrinsics, rod offsets and plate scale as the adjustment left them.";
  t.columns = {"placement",    "cameras",     "points",       "expected mm",
               "mean dev. mm", "rms dev. mm", "max |dev.| mm"};
  double rss = 0;
  int rn = 0;
  for (const auto& p : res.reverse) {
    t.rows.push_back({std::to_string(p.placement + 1), p.camera_a + " – " + p.camera_b,
                      std::to_string(p.points), f(p.expected_mm, 1), f(p.mean_deviation_mm, 4),
                      f(p.rms_deviation_mm, 4), f(p.max_abs_deviation_mm, 4)});
    rss += p.rms_deviation_mm * p.rms_deviation_mm * p.points;
    rn += p.points;
  }
  if (rn > 0)
    t.headline = "rms deviation " + f(std::sqrt(rss / rn), 4) + " mm over " + std::to_string(rn) +
                 " point pairs";
  else
    t.unavailable = "no placement has a circle seen by cameras at two pin groups";
  return r;
}

ResultRecord lineResultRecord(const Session& s, const LinePipelineResult& res, bool leave_one_out) {
  const ExtrinsicsSolution& sol = res.report.adjusted;
  ResultRecord r = recordBase(s, res.detections, sol, leave_one_out);
  r.joint_covariance = res.report.joint_covariance;
  const LineRefinedInputs& ref = res.report.refined;
  r.refined.target_scale = ref.spacing_scale;
  r.refined.target_scale_shift_sigma = ref.spacing_shift_sigma;
  r.refined.residual_sigma_px = ref.residual_sigma_px;
  r.refined.passes = ref.passes;
  // The bar as the adjustment scaled it, each camera with the model it was solved with.
  BarTargetConfig bar = res.input.target;
  for (double* v : {&bar.spacing_mm, &bar.diameter_mm, &bar.marker_diameter_mm})
    *v *= ref.spacing_scale;
  const BarTarget target(bar);
  std::vector<NamedCamera> cams;
  for (const auto& c : r.solution.cameras) cams.push_back({c.camera, c.intrinsics});
  const auto poses = posesOf(sol);
  std::map<int, const BarPlacement*> placement_of;
  for (const auto& p : res.report.placements) placement_of[p.placement] = &p;
  for (const auto& v : res.input.views) {
    const auto pit = placement_of.find(v.placement);
    if (pit == placement_of.end()) continue;  // a placement no two cameras saw: not adjusted
    const CameraExtrinsics* c = r.camera(v.camera);
    if (!c) throw InputError("result record: camera '" + v.camera + "' is not in the solution");
    const auto res_px =
        lineViewResiduals(target, c->intrinsics, poses.at(v.camera), *pit->second, v);
    RecordView& rv = viewOf(r, v.placement, v.camera);
    rv.fitted = true;
    for (size_t i = 0; i < v.circles.size() && i < res_px.size(); ++i)
      rv.points.push_back({v.circles[i].id, v.circles[i].centre_px, res_px[i]});
  }
  for (const auto& p : res.report.placements)
    r.targets.push_back({p.placement, {p.point(0), p.point(target.length())}, false});
  const LeaveOneOutCheck& l = res.leave_one_out;
  RecordLeaveOneOut& rl = r.leave_one_out;
  rl.run = !l.placements.empty();
  rl.prediction_rms_px = l.predicted_rms_px;
  rl.fitted_rms_px = l.fitted_rms_px;
  rl.skipped = static_cast<int>(l.skipped.size());
  for (const auto& lp : l.placements) {
    rl.max_shift_arcsec = std::max(rl.max_shift_arcsec, lp.rotation_change_arcsec);
    rl.max_shift_mm = std::max(rl.max_shift_mm, lp.translation_change_mm);
    rl.placements.push_back({lp.placement, true, "", lp.predicted_rms_px, lp.rotation_change_arcsec,
                             lp.translation_change_mm});
  }
  for (const auto& sk : l.skipped)
    rl.placements.push_back({sk.placement, false, sk.reason, 0, 0, 0});
  if (!rl.run) r.notes.push_back("leave-one-placement-out not run (needs 3 or more placements)");
  r.model_fit = {true, res.gate.pass, res.gate.pass ? "" : res.gate.message(), 0, 0, {}};
  for (const auto& c : res.gate.cameras)
    r.model_fit.cameras.push_back({c.camera, c.sigma0_px, c.chi2_ratio, c.size_error});
  // The paper's distance check, with the cameras' models and the bar as solved.
  RecordCheckTable& t = r.method_check;
  t.title = "Distance check (Liu, Zhang, Wei 2008, sec. 3, Table 3)";
  t.columns = {"placement", "pairs", "rms mm", "max |dev.| mm"};
  auto fill = [&](const DistanceCheck& d, const std::string& what) {
    for (const auto& p : d.placements)
      t.rows.push_back({std::to_string(p.placement + 1), std::to_string(p.pairs), f(p.rms_mm, 4),
                        f(p.max_abs_mm, 4)});
    t.headline = "rms " + f(d.rms_mm, 4) + " mm over " + std::to_string(d.pairs) + " pairs" + what;
  };
  try {
    fill(checkPointDistances(target, cams, poses, res.input.views), "");
    t.explanation =
        "Points seen by two cameras are triangulated with the calibrated extrinsics and the "
        "distance of every pair compared with the known spacing. The paper uses new placements; "
        "here the session's own placements (in-sample).";
  } catch (const SolveError& e) {
    // No point seen by two cameras (their point ranges do not overlap): complete each camera's
    // image of the bar by the paper's own eq. (1) a few points beyond what it saw.
    int added = 0;
    const auto completed =
        completedBarViews(target, cams, res.input.views, kBarCompletionPoints, &added);
    t.explanation =
        "The cameras' point ranges do not overlap, so no point is measured by two cameras. As in "
        "the paper's step 1 (sec. 2.2, eq. 1), each camera's image of the bar is completed by the "
        "1-D projective map through its own points, here up to " +
        std::to_string(kBarCompletionPoints) + " points beyond the ones it saw (" +
        std::to_string(added) +
        " completed points); the points then imaged by two cameras are triangulated with the "
        "calibrated extrinsics and every pair's distance compared with the known spacing (the "
        "paper's points 8–14 in its rig). In-sample (the session's own placements, the paper "
        "uses new ones), and it checks the calibration and the completion together.";
    try {
      fill(checkPointDistances(target, cams, poses, completed), ", points completed by eq. (1)");
    } catch (const SolveError& e2) {
      t.unavailable = std::string(e.what()) + "; with completion: " + e2.what();
    }
  }
  return r;
}

}  // namespace spancal
