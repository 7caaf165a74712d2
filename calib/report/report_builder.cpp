#include "calib/report/report_builder.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "calib/core/error.hpp"
#include "calib/report/svg.hpp"

namespace spancal::report {

namespace {

// Fills the per-camera figures and coverage from the residuals, and the summary counts.
void finish(CalibrationReport& r, const Session& s, const std::vector<RecordView>& detections,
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
      // The first used view of the camera; the record holds the result, not the images, so
      // one removed since the solve is named and the camera shown without it.
      const SessionView* first = nullptr;
      for (const auto& pl : s.placements)
        for (const auto& v : pl.views)
          if (!first && v.camera == c.name && obs.count({pl.index, v.camera})) {
            first = &v;
            c.image_placement = pl.index;
          }
      if (first && !std::filesystem::exists(s.dir / first->image)) {
        r.notes.push_back("no image of " + c.name + ": " + (s.dir / first->image).string() +
                          " is not there (removed after the solve?)");
        c.image_placement = -1;
      } else if (first) {
        c.image_png = thumbnailPng(loadViewImage(s, *first), o.image_width_px);
      }
    }
  }
  r.fit_rms_px = n > 0 ? std::sqrt(ss / n) : 0;
}

CalibrationReport start(const Session& s, const ResultRecord& rec) {
  const ExtrinsicsSolution& sol = rec.solution;
  CalibrationReport r;
  r.session_id = rec.session_id;
  r.session_dir = s.dir.string();
  r.created = s.created;
  r.method = methodName(rec.method).front();
  r.solution = sol;
  r.solution_method = sol.method;
  r.base_camera = sol.base_camera;
  for (const auto& sc : s.cameras) {
    const CameraExtrinsics* e = rec.camera(sc.name);
    if (!e) throw InputError("report: camera '" + sc.name + "' is not in the result record");
    CameraSection c;
    c.name = sc.name;
    c.base = sc.name == sol.base_camera;
    c.intrinsics = e->intrinsics;  // the model the extrinsics were solved with
    c.extrinsics = *e;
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
  throw InputError("report: camera '" + name + "' of the result record is not in the session");
}

}  // namespace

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
  // Level 3: a 360 px thumbnail of a noisy rendered image took 0.85 s at level 9 (most of a
  // report's time), 86 ms at 6 and 28 ms at 3, for 22.9 / 23.9 / 26.8 kB (docs/performance.md).
  if (!cv::imencode(".png", g, png, {cv::IMWRITE_PNG_COMPRESSION, 3}))
    throw InputError("report: cannot encode an image as PNG");
  return png;
}

CalibrationReport buildReport(const Session& s, const ResultRecord& rec, const ReportOptions& o) {
  CalibrationReport r = start(s, rec);
  std::map<std::pair<int, std::string>, guidance::ViewObservation> obs;
  for (const auto& v : rec.views) {
    if (!v.fitted) continue;
    CameraSection& c = sectionOf(r, v.camera);
    guidance::ViewObservation go{
        v.camera, c.intrinsics.width, c.intrinsics.height, true, {}, {}, {}, v.T_cam_target, {}};
    for (const auto& p : v.points) {
      c.residuals.push_back({v.placement, p.id, p.observed_px, p.residual_px});
      go.ids.push_back(p.id);
      go.points_px.push_back(p.observed_px);
    }
    obs[{v.placement, v.camera}] = go;
  }
  for (const auto& t : rec.targets) r.targets.push_back({t.placement, t.points_base, t.closed});
  finish(r, s, rec.views, obs, o);
  const RecordLeaveOneOut& l = rec.leave_one_out;
  r.loo_run = l.run;
  r.loo_rms_px = l.prediction_rms_px;
  r.loo_fitted_rms_px = l.fitted_rms_px;
  r.loo_max_shift_arcsec = l.max_shift_arcsec;
  r.loo_max_shift_mm = l.max_shift_mm;
  for (const auto& lp : l.placements)
    for (auto& p : r.placements)
      if (p.placement == lp.placement) {
        p.loo_checked = lp.checked;
        p.loo_skipped = lp.skipped;
        p.loo_rms_px = lp.rms_px;
        p.loo_shift_arcsec = lp.shift_arcsec;
        p.loo_shift_mm = lp.shift_mm;
      }
  for (const auto& v : rec.views)
    if (v.loo_rms_px >= 0)
      for (auto& p : r.placements)
        if (p.placement == v.placement)
          for (auto& line : p.views)
            if (line.camera == v.camera) line.loo_rms_px = v.loo_rms_px;
  const RecordCheckTable& t = rec.method_check;
  r.method_check = {t.title, t.explanation, t.columns, t.rows, t.headline, t.unavailable};
  r.notes.insert(r.notes.begin(), rec.notes.begin(), rec.notes.end());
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
