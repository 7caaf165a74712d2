#include "calib/pipeline/line_pipeline.hpp"

#include <algorithm>

#include "calib/core/error.hpp"

namespace spancal {

LinePipelineResult solveLineSession(const Session& s, const LinePipelineOptions& options) {
  if (s.method != Method::L)
    throw InputError(s.dir.string() + ": session is for method " + methodName(s.method) +
                     ", not L");
  LinePipelineResult out;
  out.input.target = s.bar;
  for (const auto& c : s.cameras) out.input.cameras.push_back({c.name, c.intrinsics});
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
        rep.circles = static_cast<int>(d.view.points.size());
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
  if (options.leave_one_out && s.placements.size() >= 3)
    out.leave_one_out = leaveOnePlacementOut(out.input, so, out.report);
  return out;
}

}  // namespace spancal
