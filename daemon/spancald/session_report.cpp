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

std::vector<report::GateResult> gateRows(const QualityGates& g, const ExtrinsicsSolution& sol,
                                         const std::map<std::string, int>& views,
                                         const std::vector<std::string>& names,
                                         const SolveDiagnostics& diag) {
  std::vector<report::GateResult> out;
  const GateReport gr = evaluateGates(g, sol, views, names, diag);
  for (const auto& c : gr.checks)
    out.push_back(
        {c.gate, c.subject, c.value, c.limit, !c.gate.starts_with("min_"), c.pass, unitOf(c.gate)});
  for (const auto& f : gr.failures)
    if (f.find(" not in the solution") != std::string::npos)
      out.push_back({"in_solution", f.substr(0, f.find(':')), 0, 1, false, false, ""});
  return out;
}

std::vector<std::string> cameraNames(const Session& s) {
  std::vector<std::string> names;
  for (const auto& c : s.cameras) names.push_back(c.name);
  return names;
}

}  // namespace

SolveDiagnostics diagnosticsOf(const CalibrationResult& result) {
  return diagnosticsOf(result.record);
}

SolveDiagnostics diagnosticsOf(const ResultRecord& rec) {
  SolveDiagnostics d;
  d.leave_one_out_run = rec.leave_one_out.run;
  d.leave_one_out_arcsec = rec.leave_one_out.max_shift_arcsec;
  d.leave_one_out_mm = rec.leave_one_out.max_shift_mm;
  d.model_fit_checked = rec.model_fit.checked;
  d.model_fit_pass = rec.model_fit.pass;
  d.model_fit_message = rec.model_fit.message;
  return d;
}

std::optional<ResultRecord> solvedRecord(const Session& s, std::string* why) {
  const fs::path file = s.dir / kResultRecordFile;
  if (!fs::exists(file)) {
    if (why) *why = std::string("no ") + kResultRecordFile;
    return std::nullopt;
  }
  ResultRecord rec = readResultRecord(file);
  const std::string mismatch = recordMismatch(rec, s);
  if (!mismatch.empty()) {
    if (why) *why = file.string() + " is not this session's result: " + mismatch;
    return std::nullopt;
  }
  return rec;
}

fs::path writeSolveRecord(const Session& s, const CalibrationResult& result,
                          const QualityGates& gates, const std::string& source) {
  ResultRecord rec = result.record;
  std::map<std::string, int> views;
  for (const auto& v : rec.views)
    if (v.found) ++views[v.camera];
  for (const auto& g : gateRows(gates, rec.solution, views, cameraNames(s), diagnosticsOf(rec)))
    rec.gates.push_back({g.gate, g.subject, g.value, g.limit, g.upper, g.pass, g.unit});
  rec.gates_source = source;
  return writeResultRecord(s.dir, rec, 0640);
}

report::CalibrationReport writeSessionReport(const Session& s, const CalibrationResult& result,
                                             const SessionReportOptions& options) {
  return writeSessionReport(s, result.record, options);
}

report::CalibrationReport writeSessionReport(const Session& s, const ResultRecord& rec,
                                             const SessionReportOptions& options) {
  report::ReportOptions ro;
  ro.images = options.images;
  ro.guidance.min_points = calibrationMethod(rec.method).defaultMinPointsPerView();
  report::CalibrationReport r = report::buildReport(s, rec, ro);
  std::map<std::string, int> views;
  for (const auto& c : r.cameras) views[c.name] = c.views_used;
  r.gates = gateRows(options.gates, r.solution, views, cameraNames(s), diagnosticsOf(rec));
  r.gates_source = options.gates_source;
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
