#include "daemon/spancald/session_report.hpp"

#include <nlohmann/json.hpp>

#include <fstream>
#include <map>
#include <vector>

#include "calib/io/extrinsics_file.hpp"
#include "calib/io/session.hpp"
#include "calib/report/html_report.hpp"
#include "calib/report/report_builder.hpp"

namespace spancal::daemon {

namespace fs = std::filesystem;

namespace {

std::string unitOf(const std::string& gate) {
  if (gate.ends_with("_px")) return " px";
  if (gate.ends_with("_mm")) return " mm";
  if (gate.ends_with("_arcsec")) return "″";
  return "";
}

// The daemon's gate evaluation, carried into the report model.
void fillGates(report::CalibrationReport& r, const Session& s, const CalibrationResult& result,
               const QualityGates& g, const std::string& source) {
  std::map<std::string, int> views;
  for (const auto& c : r.cameras) views[c.name] = c.views_used;
  std::vector<std::string> names;
  for (const auto& c : s.cameras) names.push_back(c.name);
  const SolveDiagnostics diag = diagnosticsOf(result);
  const GateReport gr = evaluateGates(g, r.solution, views, names, diag);
  for (const auto& c : gr.checks)
    r.gates.push_back(
        {c.gate, c.subject, c.value, c.limit, !c.gate.starts_with("min_"), c.pass, unitOf(c.gate)});
  for (const auto& f : gr.failures)
    if (f.find(" not in the solution") != std::string::npos)
      r.gates.push_back({"in_solution", f.substr(0, f.find(':')), 0, 1, false, false, ""});
  r.gates_source = source;
}

}  // namespace

SolveDiagnostics diagnosticsOf(const CalibrationResult& result) {
  SolveDiagnostics d;
  d.leave_one_out_run = result.leave_one_out.run;
  d.leave_one_out_arcsec = result.leave_one_out.max_shift_arcsec;
  d.leave_one_out_mm = result.leave_one_out.max_shift_mm;
  d.model_fit_checked = result.model_fit.checked;
  d.model_fit_pass = result.model_fit.pass;
  d.model_fit_message = result.model_fit.message;
  return d;
}

report::CalibrationReport writeSessionReport(const fs::path& session_dir,
                                             const SessionReportOptions& options) {
  const Session s = loadSession(session_dir);
  CalibrationOptions co;
  co.leave_one_out = options.leave_one_out;
  return writeSessionReport(s, calibrateSession(s, co), options);
}

report::CalibrationReport writeSessionReport(const Session& s, const CalibrationResult& result,
                                             const SessionReportOptions& options) {
  report::ReportOptions ro;
  ro.images = options.images;
  report::CalibrationReport r = calibrationMethod(result.method).report(s, result, ro);
  fillGates(r, s, result, options.gates, options.gates_source);
  // A daemon record says which revision it committed.
  if (fs::exists(s.dir / "result.json")) {
    const nlohmann::json j =
        nlohmann::json::parse(std::ifstream(s.dir / "result.json"), nullptr, false);
    if (j.is_object() && j.contains("committed_revision") &&
        j["committed_revision"].is_number_integer() && j["committed_revision"].get<int>() > 0) {
      r.committed_revision = j["committed_revision"].get<int>();
      r.committed_source = (s.dir / "result.json").string();
    }
  }
  if (options.previous) {
    ExtrinsicsMetadata meta;
    const ExtrinsicsSolution p = readExtrinsicsJson(*options.previous, &meta);
    r.previous = report::diffExtrinsics(p, meta, options.previous->string(), r.solution);
  }
  report::writeHtml(options.out.empty() ? s.dir / "report.html" : options.out, r);
  return r;
}

}  // namespace spancal::daemon
