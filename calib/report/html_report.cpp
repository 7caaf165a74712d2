#include "calib/report/html_report.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "calib/core/intrinsic_names.hpp"
#include "calib/core/pose.hpp"
#include "calib/io/atomic_file.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "calib/report/report_plots.hpp"
#include "calib/report/svg.hpp"

namespace spancal::report {

namespace {

const char* kStyle = R"(
body{font-family:"DejaVu Sans",Arial,sans-serif;margin:24px;color:#222;max-width:1180px}
h1{font-size:22px;margin:0 0 4px}h2{font-size:18px;border-bottom:2px solid #ccc;padding-bottom:3px;margin-top:28px}
h3{font-size:15px;margin:18px 0 6px}.sub{color:#555;font-size:13px}
table{border-collapse:collapse;font-size:13px;margin:6px 0}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f0f0f0}
td.l,th.l{text-align:left}.pass{color:#fff;background:#2e7d32;font-weight:bold;text-align:center}
.fail{color:#fff;background:#c62828;font-weight:bold;text-align:center}
.verdict{display:inline-block;padding:4px 14px;font-size:16px;font-weight:bold;border-radius:4px;color:#fff}
.plots{display:flex;flex-wrap:wrap;gap:10px;align-items:flex-start}
.plots svg{border:1px solid #ddd;background:#fff}.note{color:#555;font-size:13px}
.hint{color:#8a4b00;font-size:13px}.refused{color:#c62828}
)";

std::string esc(const std::string& s) { return xmlEscape(s); }

// A table cell with a number a test or reader can look up by key.
std::string keyed(const std::string& key, const std::string& text, const std::string& cls = "") {
  return "<td" + (cls.empty() ? std::string() : " class=\"" + cls + "\"") + " data-key=\"" +
         esc(key) + "\">" + esc(text) + "</td>";
}
std::string span(const std::string& key, const std::string& text) {
  return "<span data-key=\"" + esc(key) + "\">" + esc(text) + "</span>";
}
std::string td(const std::string& text, bool left = false) {
  return std::string(left ? "<td class=\"l\">" : "<td>") + esc(text) + "</td>";
}
std::string th(const std::string& text, bool left = false) {
  return std::string(left ? "<th class=\"l\">" : "<th>") + esc(text) + "</th>";
}
std::string row(const std::string& label, const std::string& cell) {
  return "<tr>" + th(label, true) + cell + "</tr>";
}
std::string vec(const Eigen::Vector3d& v, int d) {
  return num(v.x(), d) + ", " + num(v.y(), d) + ", " + num(v.z(), d);
}

std::string summary(const CalibrationReport& r) {
  std::string h = "<h2 id=\"summary\">Summary</h2>";
  if (!r.gates.empty())
    h += std::string("<p><span class=\"verdict\" style=\"background:") +
         (r.gatesPass() ? "#2e7d32" : "#c62828") + "\" data-key=\"verdict\">" +
         (r.gatesPass() ? "PASS" : "FAIL") + "</span> <span class=\"sub\">quality gates (" +
         esc(r.gates_source) + ")</span></p>";
  std::string cams;
  for (const auto& c : r.cameras)
    cams += (cams.empty() ? "" : ", ") + c.name + (c.base ? " (base)" : "");
  h += "<table>";
  h += row("method",
           keyed("method", std::string(1, r.method) + " (" + r.solution_method + ")", "l"));
  h += row("cameras", keyed("cameras", cams, "l"));
  h += row("placements used", keyed("placements_used", std::to_string(r.placements_used)));
  h += row("placements rejected",
           keyed("placements_rejected", std::to_string(r.placements_rejected)));
  h += row("views used / refused",
           "<td>" + span("views_used", std::to_string(r.views_used)) + " / " +
               span("views_refused", std::to_string(r.views_refused)) + "</td>");
  h += row("residual rms (px)", keyed("fit_rms_px", num(r.fit_rms_px, 4)));
  h += row("σ0 (px, per axis)", keyed("sigma0_px", num(r.solution.sigma0_px, 4)));
  h += row("degrees of freedom", keyed("dof", std::to_string(r.solution.dof)));
  if (r.loo_run) {
    h += row("leave-one-out prediction rms (px)", keyed("loo_rms_px", num(r.loo_rms_px, 4)));
    h += row("leave-one-out largest move (any camera)",
             "<td>" + span("loo_max_shift_arcsec", num(r.loo_max_shift_arcsec, 2)) + "″, " +
                 span("loo_max_shift_mm", num(r.loo_max_shift_mm, 4)) + " mm</td>");
  }
  h += row(
      "committed version",
      r.committed_revision
          ? keyed("committed_revision", "revision " + std::to_string(*r.committed_revision), "l")
          : keyed("committed_revision", "none in the session directory", "l"));
  h += "</table>";
  if (!r.gates.empty()) {
    h += "<h3>Quality gates</h3><table><tr>" + th("gate", true) + th("subject", true) +
         th("value") + th("limit") + th("result") + "</tr>";
    for (const auto& g : r.gates) {
      const std::string key = "gate." + g.gate + "." + g.subject;
      const bool integral = g.value == std::round(g.value) && g.limit == std::round(g.limit);
      const int d = integral ? 0 : 4;
      h += "<tr>" + td(g.gate, true) + td(g.subject, true) + keyed(key, num(g.value, d) + g.unit) +
           td((g.upper ? "≤ " : "≥ ") + num(g.limit, d) + g.unit) + "<td class=\"" +
           (g.pass ? "pass" : "fail") + "\" data-key=\"" + esc(key) + ".pass\">" +
           (g.pass ? "pass" : "FAIL") + "</td></tr>";
    }
    h += "</table>";
  } else {
    h += "<p class=\"note\">Quality gates not evaluated.</p>";
  }
  for (const auto& n : r.notes) h += "<p class=\"note\">" + esc(n) + "</p>";
  return h;
}

std::string extrinsics(const CalibrationReport& r) {
  std::string h = "<h2 id=\"extrinsics\">Extrinsics T_base_cam (base " + esc(r.base_camera) +
                  ")</h2><table><tr>" + th("camera", true) + th("translation x, y, z (mm)") +
                  th("1σ x, y, z (mm)") + th("rotation vector (deg)") +
                  th("1σ about x, y, z (arcsec)") + th("points") + th("rms (px)") + "</tr>";
  for (const auto& c : r.cameras) {
    const Eigen::AngleAxisd aa(c.extrinsics.T_base_cam.linear());
    const Eigen::Vector3d rv = aa.axis() * aa.angle() * 180.0 / std::numbers::pi;
    const std::string k = "camera." + c.name + ".";
    h += "<tr>" + td(c.name + (c.base ? " (base)" : ""), true) +
         keyed(k + "t_mm", vec(c.extrinsics.T_base_cam.translation(), 3)) +
         keyed(k + "sigma_t_mm", vec(c.extrinsics.sigma_translation_mm, 4)) + td(vec(rv, 4)) +
         keyed(k + "sigma_r_arcsec", vec(c.extrinsics.sigma_rotation_arcsec, 2)) +
         keyed(k + "points", std::to_string(c.extrinsics.points)) +
         keyed(k + "rms_px", num(c.extrinsics.rms_px, 4)) + "</tr>";
  }
  h += "</table><p class=\"note\">1σ from the covariance scaled by σ0² (docs/output-format.md); "
       "rotations are small rotations about the base axes.</p>";
  // Issue 12: the 1σ by source, and the intrinsics as refined with their shift in prior σ.
  bool any_budget = false, any_refined = false;
  for (const auto& c : r.cameras)
    any_budget = any_budget || c.extrinsics.has_budget,
    any_refined = any_refined || c.extrinsics.intrinsics_refined;
  if (any_budget) {
    h += "<h3>Error budget (1σ by source, translation mm / rotation arcsec)</h3><table><tr>" +
         th("camera", true) + th("detection noise") + th("intrinsics") + th("rod") + th("target") +
         th("total") + "</tr>";
    for (const auto& c : r.cameras) {
      if (!c.extrinsics.has_budget) continue;
      const ErrorBudget& b = c.extrinsics.budget;
      const std::string k = "camera." + c.name + ".budget.";
      auto part = [&](const std::string& key, double mm, double arcsec) {
        return keyed(k + key, num(mm, 4) + " / " + num(arcsec, 2));
      };
      h += "<tr>" + td(c.name, true) + part("noise", b.noise_mm, b.noise_arcsec) +
           part("intrinsics", b.intrinsics_mm, b.intrinsics_arcsec) +
           part("rod", b.rod_mm, b.rod_arcsec) + part("target", b.target_mm, b.target_arcsec) +
           part("total", b.total_mm, b.total_arcsec) + "</tr>";
    }
    h += "</table>";
  }
  if (any_refined) {
    h += "<h3>Intrinsics as refined (value, shift in units of the prior σ)</h3><table><tr>" +
         th("camera", true);
    for (const char* n : kIntrinsicNames) h += th(n);
    h += "</tr>";
    for (const auto& c : r.cameras) {
      if (!c.extrinsics.intrinsics_refined) continue;
      const auto lin = c.extrinsics.intrinsics.linearArray();
      const auto dist = c.extrinsics.intrinsics.dist.asArray();
      h += "<tr>" + td(c.name, true);
      for (size_t i = 0; i < 10; ++i)
        h += keyed("camera." + c.name + ".refined." + kIntrinsicNames[i],
                   num(i < 5 ? lin[i] : dist[i - 5], i < 5 ? 3 : 6) + " (" +
                       num(c.extrinsics.intrinsics_shift_sigma[i], 1) + "σ)");
      h += "</tr>";
    }
    h += "</table><p class=\"note\">Written to intrinsics_refined_&lt;camera&gt;.yaml by "
         "<code>spancal solve</code>; a shift of many σ means the intrinsics file does not "
         "belong to this camera and lens.</p>";
  }
  h += "<div class=\"plots\">" + rigSvg(r, RigView::Top) + rigSvg(r, RigView::Side) + "</div>";
  return h;
}

std::string check(const CheckTable& t) {
  std::string h =
      "<h2 id=\"check\">" + esc(t.title) + "</h2><p class=\"note\">" + esc(t.explanation) + "</p>";
  if (!t.unavailable.empty())
    return h +
           "<p class=\"hint\" data-key=\"check.unavailable\">Not available: " + esc(t.unavailable) +
           "</p>";
  h += "<p><b data-key=\"check.headline\">" + esc(t.headline) + "</b></p><table><tr>";
  for (const auto& c : t.columns) h += th(c);
  h += "</tr>";
  for (const auto& rw : t.rows) {
    h += "<tr>";
    for (const auto& c : rw) h += td(c);
    h += "</tr>";
  }
  return h + "</table>";
}

std::string previous(const CalibrationReport& r) {
  std::string h = "<h2 id=\"diff\">Change against the previous calibration</h2>";
  if (!r.previous)
    return h +
           "<p class=\"note\" data-key=\"diff.none\">No previous extrinsics given "
           "(--previous FILE) or found in the session's history.</p>";
  const auto& d = *r.previous;
  h += "<p class=\"note\">Previous: " + esc(d.source) + " (revision " + std::to_string(d.revision) +
       ", " + esc(d.created) +
       "). A move of more than ~3σ means the rig moved (or one of the two calibrations is "
       "wrong); below that it is within the noise.</p><table><tr>" +
       th("camera", true) + th("moved (mm)") + th("Δ x, y, z (mm)") + th("turned (arcsec)") +
       th("1σ now (mm / arcsec)") + th("moved / 1σ") + "</tr>";
  for (const auto& m : d.cameras) {
    const std::string k = "diff." + m.camera + ".";
    if (!m.in_previous) {
      h += "<tr>" + td(m.camera, true) +
           "<td colspan=\"5\" class=\"l\">not in the previous file</td></tr>";
      continue;
    }
    h += "<tr>" + td(m.camera, true) + keyed(k + "mm", num(m.translation_mm, 4)) +
         td(vec(m.translation_delta_mm, 4)) + keyed(k + "arcsec", num(m.rotation_arcsec, 2)) +
         td(num(m.sigma_translation_mm, 4) + " / " + num(m.sigma_rotation_arcsec, 2)) +
         td(m.sigma_translation_mm > 0
                ? num(std::max(m.translation_mm / m.sigma_translation_mm,
                               m.rotation_arcsec / std::max(m.sigma_rotation_arcsec, 1e-12)),
                      1)
                : "base") +
         "</tr>";
  }
  return h + "</table>";
}

std::string cameraSection(const CameraSection& c) {
  const std::string k = "camera." + c.name + ".";
  std::string h =
      "<h3 id=\"cam-" + esc(c.name) + "\">Camera " + esc(c.name) + (c.base ? " (base)" : "") +
      "</h3><table><tr>" + th("residual rms (px)") + th("max (px)") + th("points") +
      th("views used") + th("views refused") + th("image") + "</tr><tr>" +
      keyed(k + "residual_rms_px", num(c.rms_px, 4)) +
      keyed(k + "residual_max_px", num(c.max_px, 4)) +
      keyed(k + "residual_points", std::to_string(c.residuals.size())) +
      td(std::to_string(c.views_used)) + td(std::to_string(c.views_refused)) +
      td(std::to_string(c.intrinsics.width) + " × " + std::to_string(c.intrinsics.height)) +
      "</tr></table>";
  for (const auto& hint : c.coverage.hints)
    h += "<p class=\"hint\">Coverage: " + esc(hint) + "</p>";
  h += "<div class=\"plots\">" + residualScatterSvg(c) + residualHistogramSvg(c) + "</div>";
  h += "<div class=\"plots\">" + residualVectorSvg(c) + coverageSvg(c) + "</div>";
  return h;
}

std::string placements(const CalibrationReport& r) {
  std::string h =
      "<h2 id=\"placements\">Placements</h2><p class=\"note\">Leave-one-out: the "
      "placement is left out, the extrinsics re-solved on the rest, and the "
      "placement predicted with them: an error on data the fit did not see. "
      "“moves”: how far the worst camera moved without it.</p>";
  h += "<div class=\"plots\">" + placementSvg(r) + "</div><table><tr>" + th("placement") +
       th("camera", true) + th("status", true) + th("points") + th("rms (px)") + th("max (px)") +
       th("leave-one-out rms (px)") + th("moves (arcsec / mm)") + "</tr>";
  for (const auto& p : r.placements) {
    bool first = true;
    for (const auto& v : p.views) {
      const std::string k = "placement." + std::to_string(p.placement + 1) + "." + v.camera + ".";
      h += "<tr>" + td(first ? std::to_string(p.placement + 1) : "") + td(v.camera, true);
      if (!v.used) {
        h += "<td class=\"l refused\" colspan=\"5\">refused: " + esc(v.reason) + "</td>";
      } else {
        h += td("used", true) + td(std::to_string(v.points)) +
             keyed(k + "rms_px", num(v.rms_px, 4)) + td(num(v.max_px, 4)) +
             td(v.loo_rms_px >= 0        ? num(v.loo_rms_px, 4)
                : first && p.loo_checked ? num(p.loo_rms_px, 4) + " (placement)"
                                         : "–");
      }
      if (first) {
        const std::string pk = "placement." + std::to_string(p.placement + 1) + ".";
        h += p.loo_checked
                 ? keyed(pk + "loo", num(p.loo_shift_arcsec, 2) + " / " + num(p.loo_shift_mm, 4))
                 : td(p.loo_skipped.empty() ? "not run" : p.loo_skipped, true);
      } else {
        h += td("");
      }
      h += "</tr>";
      first = false;
    }
  }
  h += "</table><h3>Operator guidance, replayed</h3><p class=\"note\">What calib/guidance "
       "says of each placement against the ones before it (docs/report.md).</p><table><tr>" +
       th("placement") + th("guidance", true) + "</tr>";
  for (const auto& p : r.placements)
    h += "<tr>" + td(std::to_string(p.placement + 1)) +
         keyed("placement." + std::to_string(p.placement + 1) + ".guidance", p.guidance, "l") +
         "</tr>";
  return h + "</table>";
}

}  // namespace

std::string styleSheet() { return kStyle; }

std::string renderHtml(const CalibrationReport& r) {
  std::string h =
      "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\"><head>"
      "<meta charset=\"utf-8\"/><title>spancal report " +
      esc(r.session_id) + "</title><style>" + std::string(kStyle) + "</style></head><body>";
  h += "<h1>Calibration report: session " + esc(r.session_id) + "</h1><p class=\"sub\">method " +
       std::string(1, r.method) + ", " + std::to_string(r.cameras.size()) + " cameras, recorded " +
       esc(r.created) + ", " + esc(r.session_dir) + "</p>";
  h += summary(r) + extrinsics(r) + check(r.method_check) + previous(r);
  h += "<h2 id=\"cameras\">Cameras</h2><p class=\"note\">Residual = predicted − observed centre "
       "of the final solution, px. Colours in the scatter and coverage plots are placements.</p>";
  for (const auto& c : r.cameras) h += cameraSection(c);
  h += placements(r);
  h += "<p class=\"note\">Written by " + span("written_by", writtenBy()) +
       ". How to read it: docs/report.md.</p></body></html>\n";
  return h;
}

void writeHtml(const std::filesystem::path& file, const CalibrationReport& r) {
  writeFileAtomically(file, renderHtml(r), 0644);
}

}  // namespace spancal::report
