#include "calib/report/report_builder.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "calib/core/error.hpp"
#include "calib/line/line_bundle.hpp"
#include "calib/line/line_map.hpp"
#include "calib/optim/pose_refinement.hpp"
#include "calib/report/svg.hpp"

namespace spancal::report {

namespace {

std::string f(double v, int d) { return num(v, d); }

// Fills the per-camera figures and coverage from the residuals, and the summary counts.
void finish(CalibrationReport& r, const Session& s,
            const std::vector<ViewDetectionReport>& detections,
            const std::map<std::pair<int, std::string>, guidance::ViewObservation>& obs,
            const ReportOptions& o) {
  std::map<int, PlacementSection> placements;
  for (const auto& d : detections) {
    auto& p = placements[d.placement];
    p.placement = d.placement;
    ViewLine v;
    v.camera = d.camera;
    v.used = d.found;
    v.reason = d.reason;
    v.points = d.circles;
    for (const auto& vr : r.solution.views)
      if (vr.placement == d.placement && vr.camera == d.camera) {
        v.rms_px = vr.rms_px;
        v.max_px = vr.max_px;
        v.points = vr.points;
      }
    p.used = p.used || d.found;
    p.views.push_back(v);
    (d.found ? r.views_used : r.views_refused)++;
    for (auto& c : r.cameras)
      if (c.name == d.camera) (d.found ? c.views_used : c.views_refused)++;
  }
  for (auto& [k, p] : placements) {
    (p.used ? r.placements_used : r.placements_rejected)++;
    r.placements.push_back(p);
  }
  std::vector<guidance::PlacementObservation> accepted;
  for (const auto& pl : s.placements) {
    guidance::PlacementObservation po{pl.index, {}};
    for (const auto& v : pl.views) {
      const auto it = obs.find({pl.index, v.camera});
      if (it != obs.end()) po.views.push_back(it->second);
    }
    accepted.push_back(po);
  }
  // What the operator would have been told after each placement.
  for (size_t i = 0; i < accepted.size(); ++i) {
    std::vector<std::string> expected;
    for (const auto& v : s.placements[i].views) expected.push_back(v.camera);
    for (auto& v : accepted[i].views)
      for (const auto& d : detections)
        if (d.placement == accepted[i].placement && d.camera == v.camera) v.found = d.found;
    guidance::PlacementObservation cur = accepted[i];
    for (const auto& d : detections)
      if (d.placement == cur.placement && !d.found)
        cur.views.push_back({d.camera, 0, 0, false, d.reason, {}, {}, {}, {}});
    // The guidance's messages name placements as the operator saw them: from 1.
    const auto shown = [](guidance::PlacementObservation p) {
      p.placement += 1;
      return p;
    };
    std::vector<guidance::PlacementObservation> earlier;
    for (size_t j = 0; j < i; ++j) earlier.push_back(shown(accepted[j]));
    const auto a = guidance::assessPlacement(shown(cur), earlier, expected, o.guidance);
    for (auto& p : r.placements)
      if (p.placement == cur.placement) p.guidance = a.summary();
  }
  std::vector<guidance::CameraFrame> frames;
  for (const auto& c : s.cameras)
    frames.push_back({c.name, c.intrinsics.width, c.intrinsics.height});
  const guidance::CoverageReport cov = guidance::assessCoverage(accepted, frames, o.guidance);
  double ss = 0;
  int n = 0;
  for (size_t k = 0; k < r.cameras.size(); ++k) {
    auto& c = r.cameras[k];
    c.coverage = cov.cameras[k];
    double css = 0;
    for (const auto& p : c.residuals) {
      const double e2 = p.residual_px.squaredNorm();
      css += e2;
      c.max_px = std::max(c.max_px, std::sqrt(e2));
    }
    c.rms_px = c.residuals.empty() ? 0 : std::sqrt(css / double(c.residuals.size()));
    ss += css;
    n += static_cast<int>(c.residuals.size());
    if (o.images) {
      for (const auto& pl : s.placements) {
        for (const auto& v : pl.views)
          if (v.camera == c.name && obs.count({pl.index, v.camera})) {
            c.image_png = thumbnailPng(loadViewImage(s, v), o.image_width_px);
            c.image_placement = pl.index;
            break;
          }
        if (c.image_placement >= 0) break;
      }
    }
  }
  r.fit_rms_px = n > 0 ? std::sqrt(ss / n) : 0;
}

CalibrationReport start(const Session& s, const ExtrinsicsSolution& sol) {
  CalibrationReport r;
  r.session_id = s.id;
  r.session_dir = s.dir.string();
  r.created = s.created;
  r.method = methodName(s.method).front();
  r.solution = sol;
  r.solution_method = sol.method;
  r.base_camera = sol.base_camera;
  for (const auto& sc : s.cameras) {
    CameraSection c;
    c.name = sc.name;
    c.base = sc.name == sol.base_camera;
    c.intrinsics = sc.intrinsics;
    for (const auto& e : sol.cameras)
      if (e.camera == sc.name) c.extrinsics = e;
    r.cameras.push_back(c);
  }
  // A committed (or solved) extrinsics file already in the session directory.
  const auto file = s.dir / kExtrinsicsJson;
  if (std::filesystem::exists(file)) {
    ExtrinsicsMetadata meta;
    readExtrinsicsJson(file, &meta);
    r.committed_revision = meta.revision;
    r.committed_source = file.string();
  }
  return r;
}

CameraSection& sectionOf(CalibrationReport& r, const std::string& name) {
  for (auto& c : r.cameras)
    if (c.name == name) return c;
  throw InputError("report: camera '" + name + "' is not in the session");
}

}  // namespace

std::vector<TargetView> completedBarViews(const BarTarget& target, const Session& s,
                                          const std::vector<TargetView>& views, int extend,
                                          int* added) {
  std::vector<TargetView> out;
  for (const auto& v : views) {
    out.push_back(v);
    if (v.circles.size() < 3) continue;
    const CameraIntrinsics& K = s.camera(v.camera).intrinsics;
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

std::vector<unsigned char> thumbnailPng(const cv::Mat& image, int width_px) {
  cv::Mat g = image;
  if (g.depth() == CV_16U) {
    double lo = 0, hi = 0;
    cv::minMaxLoc(g, &lo, &hi);
    g.convertTo(g, CV_8U, 255.0 / std::max(hi, 1.0));
  }
  if (g.cols > width_px) {
    cv::Mat small;
    const double s = double(width_px) / g.cols;
    cv::resize(g, small, {}, s, s, cv::INTER_AREA);
    g = small;
  }
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", g, png, {cv::IMWRITE_PNG_COMPRESSION, 9}))
    throw InputError("report: cannot encode an image as PNG");
  return png;
}

CalibrationReport buildRodReport(const Session& s, const RodPipelineResult& res,
                                 const ReportOptions& o) {
  const RodSolution& sol = res.joint;
  CalibrationReport r = start(s, sol.extrinsics);
  const CircleGridTarget target(res.input.target);
  const std::vector<TargetView> views = validateRodInput(res.input);
  std::map<std::string, int> cam_index;
  for (size_t k = 0; k < res.input.cameras.size(); ++k)
    cam_index[res.input.cameras[k].name] = static_cast<int>(k);
  std::map<std::pair<int, std::string>, guidance::ViewObservation> obs;
  for (const auto& v : views) {
    const int k = cam_index.at(v.camera);
    const CameraIntrinsics& K = res.input.cameras[static_cast<size_t>(k)].intrinsics;
    const Pose T_cam_target = sol.parameters.T_base_cam[static_cast<size_t>(k)].inverse() *
                              sol.parameters.T_base_rod.at(v.placement) *
                              Eigen::Translation3d(res.input.rod.offset(v.group));
    CameraSection& c = sectionOf(r, v.camera);
    guidance::ViewObservation go{v.camera, K.width, K.height, true, {}, {}, {}, {}, {}};
    for (const auto& ob : v.circles) {
      const TargetCircle& tc = target.circle(ob.id);
      const Eigen::Vector2d e =
          predictCircleCentre(K, tc, T_cam_target, o.centre_model) - ob.centre_px;
      c.residuals.push_back({v.placement, ob.id, ob.centre_px, e});
      go.ids.push_back(ob.id);
      go.points_px.push_back(ob.centre_px);
    }
    for (const auto& vp : sol.view_poses)
      if (vp.placement == v.placement && vp.camera == v.camera) go.T_cam_target = vp.T_cam_target;
    obs[{v.placement, v.camera}] = go;
    // The plate at this group, in the base frame.
    const auto& cfg = res.input.target;
    const double hx = 0.5 * (cfg.cols - 1) * cfg.pitch_x_mm + cfg.plate_margin_mm;
    const double hy = 0.5 * (cfg.rows - 1) * cfg.pitch_y_mm + cfg.plate_margin_mm;
    const Pose T_base_target = sol.parameters.T_base_cam[static_cast<size_t>(k)] * T_cam_target;
    TargetOutline out{v.placement, {}, true};
    for (const auto& [x, y] : {std::pair{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}})
      out.points_base.push_back(T_base_target * Eigen::Vector3d(x, y, 0));
    r.targets.push_back(out);
  }
  finish(r, s, res.detections, obs, o);
  // Leave-one-placement-out.
  const LeaveOneOutReport& l = res.leave_one_out;
  r.loo_run = !l.placements.empty();
  r.loo_rms_px = l.prediction_rms_px;
  r.loo_fitted_rms_px = r.fit_rms_px;
  r.loo_max_shift_arcsec = l.max_shift_arcsec;
  r.loo_max_shift_mm = l.max_shift_mm;
  for (const auto& lp : l.placements)
    for (auto& p : r.placements)
      if (p.placement == lp.placement) {
        p.loo_checked = lp.skipped.empty();
        p.loo_skipped = lp.skipped;
        double ss = 0;
        int n = 0;
        for (const auto& pr : lp.predictions) {
          ss += pr.rms_px * pr.rms_px * pr.points;
          n += pr.points;
          for (auto& v : p.views)
            if (v.camera == pr.camera) v.loo_rms_px = pr.rms_px;
        }
        p.loo_rms_px = n > 0 ? std::sqrt(ss / n) : 0;
        for (const auto& sh : lp.shifts) {
          p.loo_shift_arcsec = std::max(p.loo_shift_arcsec, sh.rotation_arcsec);
          p.loo_shift_mm = std::max(p.loo_shift_mm, sh.translation_mm);
        }
      }
  if (!r.loo_run) r.notes.push_back("leave-one-placement-out not run (needs 2 or more placements)");
  // The paper's reverse calculation.
  CheckTable& t = r.method_check;
  t.title = "Reverse calculation (Wu et al. 2018, sec. 4.3)";
  t.explanation =
      "Every circle seen at two pin groups is reconstructed in the base frame from each camera's "
      "own target pose and its extrinsics; the distance between the two reconstructions should "
      "equal the rod offset. With one placement and the closed form this is zero by "
      "construction; here it uses the joint solution over all placements (in-sample).";
  t.columns = {"placement",    "cameras",     "points",       "expected mm",
               "mean dev. mm", "rms dev. mm", "max |dev.| mm"};
  double ss = 0;
  int n = 0;
  for (const auto& p : res.reverse) {
    t.rows.push_back({std::to_string(p.placement + 1), p.camera_a + " – " + p.camera_b,
                      std::to_string(p.points), f(p.expected_mm, 1), f(p.mean_deviation_mm, 4),
                      f(p.rms_deviation_mm, 4), f(p.max_abs_deviation_mm, 4)});
    ss += p.rms_deviation_mm * p.rms_deviation_mm * p.points;
    n += p.points;
  }
  if (n > 0)
    t.headline = "rms deviation " + f(std::sqrt(ss / n), 4) + " mm over " + std::to_string(n) +
                 " point pairs";
  else
    t.unavailable = "no placement has a circle seen by cameras at two pin groups";
  return r;
}

CalibrationReport buildLineReport(const Session& s, const LinePipelineResult& res,
                                  const ReportOptions& o) {
  const ExtrinsicsSolution& sol = res.report.adjusted;
  CalibrationReport r = start(s, sol);
  const BarTarget target(res.input.target);
  const auto poses = posesOf(sol);
  std::map<int, const BarPlacement*> placement_of;
  for (const auto& p : res.report.placements) placement_of[p.placement] = &p;
  std::map<std::pair<int, std::string>, guidance::ViewObservation> obs;
  for (const auto& v : res.input.views) {
    const auto pit = placement_of.find(v.placement);
    if (pit == placement_of.end()) continue;  // a placement no two cameras saw: not adjusted
    CameraSection& c = sectionOf(r, v.camera);
    const auto res_px =
        lineViewResiduals(target, c.intrinsics, poses.at(v.camera), *pit->second, v);
    guidance::ViewObservation go{
        v.camera, c.intrinsics.width, c.intrinsics.height, true, {}, {}, {}, {}, {}};
    for (size_t i = 0; i < v.circles.size() && i < res_px.size(); ++i) {
      c.residuals.push_back({v.placement, v.circles[i].id, v.circles[i].centre_px, res_px[i]});
      go.ids.push_back(v.circles[i].id);
      go.points_px.push_back(v.circles[i].centre_px);
    }
    obs[{v.placement, v.camera}] = go;
  }
  for (const auto& p : res.report.placements)
    r.targets.push_back({p.placement, {p.point(0), p.point(target.length())}, false});
  finish(r, s, res.detections, obs, o);
  const LeaveOneOutCheck& l = res.leave_one_out;
  r.loo_run = !l.placements.empty();
  r.loo_rms_px = l.predicted_rms_px;
  r.loo_fitted_rms_px = l.fitted_rms_px;
  for (const auto& lp : l.placements) {
    r.loo_max_shift_arcsec = std::max(r.loo_max_shift_arcsec, lp.rotation_change_arcsec);
    r.loo_max_shift_mm = std::max(r.loo_max_shift_mm, lp.translation_change_mm);
    for (auto& p : r.placements)
      if (p.placement == lp.placement) {
        p.loo_checked = true;
        p.loo_rms_px = lp.predicted_rms_px;
        p.loo_shift_arcsec = lp.rotation_change_arcsec;
        p.loo_shift_mm = lp.translation_change_mm;
      }
  }
  if (!r.loo_run) r.notes.push_back("leave-one-placement-out not run (needs 3 or more placements)");
  CheckTable& t = r.method_check;
  t.title = "Distance check (Liu, Zhang, Wei 2008, sec. 3, Table 3)";
  t.columns = {"placement", "pairs", "rms mm", "max |dev.| mm"};
  std::vector<NamedCamera> cams;
  for (const auto& c : s.cameras) cams.push_back({c.name, c.intrinsics});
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
        completedBarViews(target, s, res.input.views, o.bar_completion_points, &added);
    t.explanation =
        "The cameras' point ranges do not overlap, so no point is measured by two cameras. As in "
        "the paper's step 1 (sec. 2.2, eq. 1), each camera's image of the bar is completed by the "
        "1-D projective map through its own points, here up to " +
        std::to_string(o.bar_completion_points) + " points beyond the ones it saw (" +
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

PreviousDiff diffExtrinsics(const ExtrinsicsSolution& prev, const ExtrinsicsMetadata& meta,
                            const std::string& source, const ExtrinsicsSolution& cur) {
  PreviousDiff d;
  d.source = source;
  d.revision = meta.revision;
  d.created = meta.created;
  for (const auto& c : cur.cameras) {
    CameraMove m;
    m.camera = c.camera;
    const CameraSigma sigma = cameraSigma(c);  // the camera's one 1σ (docs/conventions.md)
    m.sigma_rotation_arcsec = sigma.rotation_arcsec, m.sigma_translation_mm = sigma.translation_mm;
    const auto it = std::find_if(prev.cameras.begin(), prev.cameras.end(),
                                 [&](const CameraExtrinsics& p) { return p.camera == c.camera; });
    if (it == prev.cameras.end()) {
      m.in_previous = false;
    } else {
      m.rotation_arcsec =
          rotationAngleArcsec(it->T_base_cam.linear().transpose() * c.T_base_cam.linear());
      m.translation_delta_mm = c.T_base_cam.translation() - it->T_base_cam.translation();
      m.translation_mm = m.translation_delta_mm.norm();
    }
    d.cameras.push_back(m);
  }
  return d;
}

}  // namespace spancal::report
