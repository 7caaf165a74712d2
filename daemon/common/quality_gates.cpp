#include "daemon/common/quality_gates.hpp"

#include <cmath>
#include <cstdio>

namespace spancal::daemon {

namespace {

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

void check(GateReport& r, const std::string& gate, const std::string& subject, double value,
           double limit, bool upper, const std::string& unit) {
  const bool pass = std::isfinite(value) && (upper ? value <= limit : value >= limit);
  r.checks.push_back({gate, subject, value, limit, pass});
  if (!pass) {
    r.pass = false;
    r.failures.push_back(subject + ": " + gate + " " + fmt(value) + unit + (upper ? " > " : " < ") +
                         fmt(limit) + unit);
  }
}

}  // namespace

GateReport evaluateGates(const QualityGates& g, const ExtrinsicsSolution& s,
                         const std::map<std::string, int>& views_per_camera,
                         const std::vector<std::string>& cameras, const SolveDiagnostics& diag) {
  GateReport r;
  double ss = 0;
  int n = 0;
  for (const auto& c : s.cameras) {
    ss += c.rms_px * c.rms_px * c.points;
    n += c.points;
  }
  check(r, "max_rms_px", "fit", n > 0 ? std::sqrt(ss / n) : NAN, g.max_rms_px, true, " px");
  for (const auto& name : cameras) {
    const auto it = views_per_camera.find(name);
    check(r, "min_views_per_camera", name, it == views_per_camera.end() ? 0 : it->second,
          g.min_views_per_camera, false, "");
    const CameraExtrinsics* c = nullptr;
    for (const auto& e : s.cameras)
      if (e.camera == name) c = &e;
    if (!c) {
      r.pass = false;
      r.failures.push_back(name + ": not in the solution");
      continue;
    }
    check(r, "max_camera_rms_px", name, c->rms_px, g.max_camera_rms_px, true, " px");
    if (name == s.base_camera) continue;
    // The camera's one 1σ (docs/conventions.md), translation first as everywhere it is shown.
    const CameraSigma sigma = cameraSigma(*c);
    check(r, "max_sigma_translation_mm", name, sigma.translation_mm, g.max_sigma_translation_mm,
          true, " mm");
    check(r, "max_sigma_rotation_arcsec", name, sigma.rotation_arcsec, g.max_sigma_rotation_arcsec,
          true, "\"");
  }
  if (diag.leave_one_out_run) {
    check(r, "max_leave_one_out_arcsec", "fit", diag.leave_one_out_arcsec,
          g.max_leave_one_out_arcsec, true, "\"");
    check(r, "max_leave_one_out_mm", "fit", diag.leave_one_out_mm, g.max_leave_one_out_mm, true,
          " mm");
  }
  if (diag.model_fit_checked) {
    r.checks.push_back(
        {"model_fit", "fit", diag.model_fit_pass ? 1.0 : 0.0, 1, diag.model_fit_pass});
    if (!diag.model_fit_pass) {
      r.pass = false;
      r.failures.push_back("fit: the model does not fit the session: " + diag.model_fit_message);
    }
  }
  return r;
}

}  // namespace spancal::daemon
