#include "daemon/common/session_report.hpp"

#include <nlohmann/json.hpp>

#include <fstream>
#include <map>
#include <vector>

#include "calib/io/extrinsics_file.hpp"
#include "calib/io/session.hpp"
#include "calib/report/html_report.hpp"
#include "calib/report/report_builder.hpp"
#include "daemon/common/revision_files.hpp"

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

// The diff against the revision `previous` names, from its result record. A revision that
// predates the record, or a loose extrinsics.json, is diffed from its extrinsics.json (T_base_cam
// is all a diff needs), and the diff's source says so: never silently.
report::PreviousDiff previousDiff(const fs::path& previous, const ExtrinsicsSolution& now) {
  std::error_code ec;
  const bool loose =
      fs::is_regular_file(previous, ec) &&
      !fs::is_regular_file(fs::canonical(previous, ec).parent_path() / kManifestFile);
  if (loose) {
    ExtrinsicsMetadata meta;
    const ExtrinsicsSolution p = readExtrinsicsJson(previous, &meta);
    return report::diffExtrinsics(
        p, meta, previous.string() + " — a loose file, not a committed revision", now);
  }
  const fs::path dir = resolveRevisionDir(previous);
  try {
    const CommittedResult c = readCommittedResult(dir);
    const ExtrinsicsMetadata meta{c.commit.session_id, c.commit.created, c.commit.revision};
    return report::diffExtrinsics(c.record.solution, meta, (dir / kResultRecordFile).string(), now);
  } catch (const RevisionPredatesRecord&) {
    ExtrinsicsMetadata meta;
    const ExtrinsicsSolution p = readExtrinsicsJson(dir / kExtrinsicsJson, &meta);
    return report::diffExtrinsics(
        p, meta, (dir / kExtrinsicsJson).string() + " — the revision predates the result record",
        now);
  }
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

ResultRecord recordToCommit(const fs::path& session_dir, const ExtrinsicsSolution& judged) {
  const std::string refused = "commit refused (nothing committed): ";
  std::string why;
  std::optional<ResultRecord> rec;
  try {
    rec = solvedRecord(loadSession(session_dir), &why);
  } catch (const std::exception& e) {
    throw InputError(refused + e.what());
  }
  if (!rec)
    throw InputError(refused + session_dir.string() + ": " + why +
                     "; a revision holds its session's result record (the log says why the solve "
                     "wrote none): calibrate again");
  const fs::path file = session_dir / kResultRecordFile;
  if (rec->solution.cameras.size() != judged.cameras.size())
    throw InputError(refused + file.string() +
                     ": its cameras are not the solve's the gates judged");
  for (const auto& c : judged.cameras) {
    const CameraExtrinsics* r = rec->camera(c.camera);
    if (!r || r->T_base_cam.matrix() != c.T_base_cam.matrix())
      throw InputError(refused + file.string() + ": camera '" + c.camera +
                       "': not the solution the quality gates judged (the file was replaced or "
                       "edited after the solve)");
  }
  return *rec;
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
  if (options.previous) r.previous = previousDiff(*options.previous, r.solution);
  report::writeHtml(options.out.empty() ? s.dir / "report.html" : options.out, r);
  return r;
}

}  // namespace spancal::daemon
