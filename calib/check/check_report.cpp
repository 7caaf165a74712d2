#include "calib/check/check_report.hpp"

#include <cmath>
#include <set>

#include "calib/io/atomic_file.hpp"
#include "calib/report/html_report.hpp"
#include "calib/report/report_builder.hpp"
#include "calib/report/svg.hpp"

namespace spancal {

namespace {

using report::num;
using report::xmlEscape;

std::string cell(const std::string& text, const std::string& key = {}, bool left = false) {
  std::string h = left ? "<td class=\"l\"" : "<td";
  if (!key.empty()) h += " data-key=\"" + xmlEscape(key) + "\"";
  return h + ">" + xmlEscape(text) + "</td>";
}

std::string verdictColour(CheckVerdict v) {
  switch (v) {
    case CheckVerdict::Holds:
      return "#2e7d32";
    case CheckVerdict::CannotTell:
      return "#8a4b00";
    default:
      return "#c62828";
  }
}

}  // namespace

std::string checkReportHtml(const SessionCheck& c, const Session& s,
                            const std::string& committed_file, int committed_revision) {
  const RigCheck& k = c.check;
  std::string h =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!DOCTYPE html>\n<html "
      "xmlns=\"http://www.w3.org/1999/xhtml\"><head><meta charset=\"UTF-8\"/><title>Rig check "
      "" +
      xmlEscape(s.id) + "</title><style>" + report::styleSheet() + "</style></head><body>";
  h += "<h1>Rig check: session " + xmlEscape(s.id) + "</h1><p class=\"sub\">against " +
       xmlEscape(committed_file) + " (revision " + std::to_string(committed_revision) + "), " +
       std::to_string(k.placements) + " placement" + (k.placements == 1 ? "" : "s") + ", " +
       std::to_string(k.tests) + " tests sharing the false-alarm rate</p>";
  h += "<p><span class=\"verdict\" style=\"background:" + verdictColour(k.verdict) +
       "\" data-key=\"verdict\">" + xmlEscape(checkVerdictName(k.verdict)) + "</span></p>";
  h += "<p><b data-key=\"summary\">" + xmlEscape(k.summary) + "</b></p>";
  for (size_t i = 0; i < k.notes.size(); ++i)
    h += "<p class=\"note\" data-key=\"notes." + std::to_string(i) + "\">" + xmlEscape(k.notes[i]) +
         "</p>";
  h += "<p class=\"note\">Nothing was committed: the extrinsics file is unchanged. The change is "
       "the check's own estimate of each camera against the committed one, relative to the base "
       "camera; its distance is Mahalanobis over both covariances (docs/check.md).</p>";

  h += "<h2 id=\"cameras\">Cameras</h2><table><tr><th class=\"l\">camera</th><th>verdict</th>"
       "<th>change (mm)</th><th>1σ (mm)</th><th>change (″)</th><th>1σ (″)</th>"
       "<th>distance (σ)</th><th>limit (σ)</th><th>residual scale (px)</th>"
       "<th>committed scale (px)</th><th>ratio (limit)</th><th>RMS, committed held (px)</th>"
       "<th class=\"l\">message</th></tr>";
  for (const auto& cc : k.cameras) {
    const std::string key = "camera." + cc.camera;
    h += "<tr>" + cell(cc.camera + (cc.reference ? " (base)" : ""), {}, true) +
         "<td style=\"color:#fff;background:" + verdictColour(cc.verdict) + "\" data-key=\"" +
         xmlEscape(key + ".verdict") + "\">" + xmlEscape(checkVerdictName(cc.verdict)) + "</td>";
    if (cc.change_determined)
      h += cell(num(cc.translation_mm, 4), key + ".translation_mm") +
           cell(num(cc.sigma_translation_mm, 4)) +
           cell(num(cc.rotation_arcsec, 2), key + ".rotation_arcsec") +
           cell(num(cc.sigma_rotation_arcsec, 2)) +
           cell(num(cc.mahalanobis, 2), key + ".mahalanobis") + cell(num(cc.mahalanobis_limit, 2));
    else
      h += "<td colspan=\"6\" class=\"l\">" +
           xmlEscape(cc.reference ? "reference" : "not determined") + "</td>";
    if (cc.fit_tested)
      h += cell(num(cc.fit_sigma_px, 4)) + cell(num(cc.fit_reference_sigma_px, 4)) +
           cell(num(std::sqrt(cc.fit_ratio), 2) + "× (" + num(std::sqrt(cc.fit_limit), 2) + "×)",
                key + ".fit") +
           cell(num(cc.fixed_rms_px, 4));
    else
      h += "<td colspan=\"4\" class=\"l\">" +
           xmlEscape(cc.verdict == CheckVerdict::CannotTell ? cc.reason : cc.fit_reference) +
           "</td>";
    h += cell(cc.message, key + ".message", true) + "</tr>";
  }
  h += "</table>";

  // One image per camera: what the check saw.
  h += "<h2 id=\"images\">Images</h2><div class=\"plots\">";
  std::set<std::string> shown;
  for (const auto& p : s.placements)
    for (const auto& v : p.views) {
      if (!shown.insert(v.camera).second) continue;
      try {
        const auto png = report::thumbnailPng(loadViewImage(s, v), 300);
        h += "<div><p class=\"note\">" + xmlEscape(v.camera) + ", placement " +
             std::to_string(p.index) + "</p><img alt=\"" + xmlEscape(v.camera) +
             "\" src=\"data:image/png;base64," + report::base64(png) + "\"/></div>";
      } catch (const std::exception& e) {
        h += "<p class=\"hint\">" + xmlEscape(v.camera) + ": no image (" + xmlEscape(e.what()) +
             ")</p>";
      }
    }
  h += "</div>";
  h += "<h2 id=\"views\">Views</h2><table><tr><th>placement</th><th class=\"l\">camera</th>"
       "<th>circles</th><th>detector σ (px)</th><th class=\"l\">found</th></tr>";
  for (const auto& d : c.detections)
    h += "<tr>" + cell(std::to_string(d.placement)) + cell(d.camera, {}, true) +
         cell(std::to_string(d.detection.circles.size())) + cell(num(checkCentreSigmaPx(d), 4)) +
         cell(d.detection.found ? "yes" : "no: " + d.detection.reason, {}, true) + "</tr>";
  h += "</table></body></html>\n";
  return h;
}

void writeCheckReport(const std::filesystem::path& file, const SessionCheck& check,
                      const Session& session, const std::string& committed_file,
                      int committed_revision) {
  writeFileAtomically(file, checkReportHtml(check, session, committed_file, committed_revision),
                      0644);
}

}  // namespace spancal
