#include "calib/pipeline/line_pipeline.hpp"

#include <algorithm>
#include <cmath>

#include "calib/core/error.hpp"

namespace spancal {

LineUncertainty lineUncertaintyOf(const Session& s) {
  LineUncertainty u;
  const SessionTolerances& t = s.tolerances;
  for (const auto& c : s.cameras) {
    IntrinsicsCovariance C = IntrinsicsCovariance::Zero();
    if (c.intrinsics_covariance)
      C = *c.intrinsics_covariance;
    else
      for (int i = 0; i < 10; ++i)
        C(i, i) =
            t.intrinsics_sigma[static_cast<size_t>(i)] * t.intrinsics_sigma[static_cast<size_t>(i)];
    if (C.diagonal().maxCoeff() > 0) u.intrinsics[c.name] = C;
  }
  // The temperature's 1σ scales the bar as its pitch's does (lineTargetOf applies the difference).
  u.spacing_scale_sigma =
      std::hypot(t.bar_scale_sigma, t.bar_expansion_per_k * t.temperature_sigma_k);
  return u;
}

BarTargetConfig lineTargetOf(const Session& s) {
  BarTargetConfig b = s.bar;
  const SessionTolerances& t = s.tolerances;
  const double stretch = 1 + t.bar_expansion_per_k * t.temperature_difference_k;
  for (double* v : {&b.spacing_mm, &b.diameter_mm, &b.marker_diameter_mm}) *v *= stretch;
  return b;
}

LinePipelineResult solveLineSession(const Session& s, const LinePipelineOptions& options) {
  if (s.method != Method::L)
    throw InputError(s.dir.string() + ": session is for method " + methodName(s.method) +
                     ", not L");
  LinePipelineResult out;
  out.input.target = lineTargetOf(s);
  for (const auto& c : s.cameras) out.input.cameras.push_back({c.name, c.intrinsics});
  out.input.uncertainty = lineUncertaintyOf(s);
  const BarTarget target(s.bar);
  for (const auto& placement : s.placements) {
    for (const auto& view : placement.views) {
      const cv::Mat image = loadViewImage(s, view);
      ViewDetectionReport rep;
      rep.placement = placement.index;
      rep.camera = view.camera;
      rep.image = view.image.string();
      try {
        const LineDetection d = detectBar(image, target, s.camera(view.camera).intrinsics,
                                          view.camera, placement.index, options.detector);
        rep.found = true;
        rep.circles = static_cast<int>(d.view.circles.size());
        out.input.views.push_back(d.view);
      } catch (const SolveError& e) {
        rep.reason = e.what();  // the detector's refusal: this view is left out
      }
      out.detections.push_back(rep);
    }
  }
  requireEveryCameraDetected(s, out.detections, "the bar");
  LineSolveOptions so = options.solver;
  if (so.base_camera.empty()) so.base_camera = s.base_camera;
  out.report = solveLineDetailed(out.input, so);
  out.gate = checkLineModelFit(out.input, out.report);
  if (options.leave_one_out && s.placements.size() >= 3)
    out.leave_one_out = leaveOnePlacementOut(out.input, so, out.report);
  return out;
}

}  // namespace spancal
