#include "calib/pipeline/line_pipeline.hpp"

#include "calib/io/method_parts.hpp"

#include <algorithm>
#include <cmath>

#include "calib/core/error.hpp"

namespace spancal {

namespace {

// Method L's detector: the bar, built once. The detector's refusal (no consistent bar, an
// unusable image) is the view's reason.
class BarViewDetector final : public ViewDetector {
 public:
  explicit BarViewDetector(const BarTargetConfig& bar) : target_(bar) {}

  ViewDetection detect(const std::string& camera, const CameraIntrinsics& intrinsics,
                       const cv::Mat& image) const override {
    ViewDetection v;
    if (const auto why = imageSizeMismatch(intrinsics, image)) {
      v.reason = *why;
      return v;
    }
    try {
      LineDetection d = detectBar(image, target_, intrinsics, camera, -1);
      v.found = true;
      v.circles = std::move(d.view.circles);
    } catch (const std::exception& e) {  // SolveError: no consistent bar; InputError: bad image
      v.reason = std::string("bar not found: ") + e.what();
    }
    return v;
  }

 private:
  BarTarget target_;
};

}  // namespace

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

std::unique_ptr<ViewDetector> makeBarViewDetector(const BarTargetConfig& bar) {
  return std::make_unique<BarViewDetector>(bar);
}

LinePipelineResult solveLineSession(const Session& s, const LinePipelineOptions& options) {
  // Detected with the nominal bar, as the service does (the detector's tolerances are far wider
  // than a temperature's stretch); solved with the bar at the session's temperature.
  return solveLineSession(
      s, detectSession(s, BarViewDetector(s.bar), sessionCameraModels(s), options.threads),
      options);
}

LinePipelineResult solveLineSession(const Session& s, const SessionDetections& detections,
                                    const LinePipelineOptions& options) {
  if (s.method != Method::L)
    throw InputError(s.dir.string() + ": session is for method " + methodName(s.method) +
                     ", not L");
  // loadSession refuses them; a session built in memory (the service's) is refused here.
  if (!s.free_views.empty())
    throw InputError(s.dir.string() + ": " + std::to_string(s.free_views.size()) +
                     " free view(s): " + spec::BarParts::kNoFreeViews);
  requirePlacements(s);
  requireDetectionsOf(s, detections);
  LinePipelineResult out;
  out.input.target = lineTargetOf(s);
  for (const auto& c : s.cameras) out.input.cameras.push_back({c.name, c.intrinsics});
  out.input.uncertainty = lineUncertaintyOf(s);
  out.input.views = targetViewsOf(s, detections);
  out.detections = detections;
  requireEveryCameraDetected(s, out.detections, "the bar");
  LineSolveOptions so = options.solver;
  if (so.base_camera.empty()) so.base_camera = s.base_camera;
  out.report = solveLineDetailed(out.input, so);
  LineGateOptions gate;
  gate.solver = so;  // the diagnosis re-solves its candidates as the session was solved
  out.gate = checkLineModelFit(out.input, out.report, gate);
  if (options.leave_one_out && s.placements.size() >= 3)
    out.leave_one_out = leaveOnePlacementOut(out.input, so, out.report, 0, options.threads);
  return out;
}

}  // namespace spancal
