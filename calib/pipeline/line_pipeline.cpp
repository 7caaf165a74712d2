#include "calib/pipeline/line_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "calib/core/error.hpp"
#include "calib/core/parallel.hpp"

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
  // Every view decoded and detected on its own (calib/core/parallel.hpp), into its slot; the
  // slots are read in session order, so the result does not depend on the thread count.
  struct Slot {
    const SessionPlacement* placement;
    const SessionView* view;
    ViewDetectionReport rep;
    std::optional<TargetView> detected;
  };
  std::vector<Slot> slots;
  for (const auto& placement : s.placements)
    for (const auto& view : placement.views) slots.push_back({&placement, &view, {}, {}});
  parallelFor(slots.size(), options.threads, [&](std::size_t i) {
    Slot& slot = slots[i];
    const cv::Mat image = loadViewImage(s, *slot.view);
    ViewDetectionReport& rep = slot.rep;
    rep.placement = slot.placement->index;
    rep.camera = slot.view->camera;
    rep.image = slot.view->image.string();
    try {
      const LineDetection d = detectBar(image, target, s.camera(slot.view->camera).intrinsics,
                                        slot.view->camera, slot.placement->index, options.detector);
      rep.found = true;
      rep.circles = static_cast<int>(d.view.circles.size());
      slot.detected = d.view;
    } catch (const SolveError& e) {
      rep.reason = e.what();  // the detector's refusal: this view is left out
    }
  });
  for (auto& slot : slots) {
    if (slot.detected) out.input.views.push_back(std::move(*slot.detected));
    out.detections.push_back(std::move(slot.rep));
  }
  requireEveryCameraDetected(s, out.detections, "the bar");
  LineSolveOptions so = options.solver;
  if (so.base_camera.empty()) so.base_camera = s.base_camera;
  out.report = solveLineDetailed(out.input, so);
  out.gate = checkLineModelFit(out.input, out.report);
  if (options.leave_one_out && s.placements.size() >= 3)
    out.leave_one_out = leaveOnePlacementOut(out.input, so, out.report, 0, options.threads);
  return out;
}

}  // namespace spancal
