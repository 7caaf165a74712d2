#pragma once
// The calibration report of one recorded session (calib/report, docs/report.md), with the
// daemon's own quality gates: what `spancal report SESSION_DIR` writes and what the service
// writes into every session it solved. The report is built from the solve's result record
// (calib/io/result_record.hpp): the service passes the one it solved, `spancal report` reads the
// session's solution.json, so nothing is solved twice.
#include <filesystem>
#include <optional>
#include <string>

#include "calib/controller/calibration_method.hpp"
#include "calib/report/report_model.hpp"
#include "daemon/common/quality_gates.hpp"

namespace spancal::daemon {

struct SessionReportOptions {
  std::filesystem::path out;  // default: <session>/report.html
  // The revision to diff against: a revision folder, a file in one, or spancald's [output] dir
  // (resolveRevisionDir); a loose extrinsics.json (no SHA256SUMS beside it) is read as a file,
  // and the report's diff says so.
  std::optional<std::filesystem::path> previous;
  QualityGates gates;                              // the limits the report judges by
  std::string gates_source = "spancald defaults";  // where they came from (shown)
  bool images = true;
};

// The report of `session` from its result record (calib/io/result_record.hpp; nothing is
// solved): evaluates the gates, takes the committed revision from the session's result.json (a
// daemon record) and writes the HTML file. Returns the report model.
report::CalibrationReport writeSessionReport(const Session& session, const ResultRecord& record,
                                             const SessionReportOptions& options);
// The same from a solve's result (its record).
report::CalibrationReport writeSessionReport(const Session& session,
                                             const CalibrationResult& result,
                                             const SessionReportOptions& options);
// What the gates need of a calibration: leave-one-out and the model fit.
SolveDiagnostics diagnosticsOf(const CalibrationResult& result);
SolveDiagnostics diagnosticsOf(const ResultRecord& record);

// The session's solution.json when it is the result of this session (recordMismatch); nullopt
// with `why` ("no solution.json", or why it is not this session's) otherwise. Throws InputError
// naming the file and key when there is one that cannot be read.
std::optional<ResultRecord> solvedRecord(const Session& session, std::string* why);

// The result record a commit of the session in `session_dir` puts into the revision: its
// solution.json, when it is the session's (recordMismatch) and holds the solution the quality
// gates judged (`judged`). Throws InputError saying why not ("commit refused: …"): a revision is
// never written without its record.
ResultRecord recordToCommit(const std::filesystem::path& session_dir,
                            const ExtrinsicsSolution& judged);

// Writes the solve's result record into the session folder with the quality gates `gates`
// evaluated into it (source: where their limits came from); returns the file.
std::filesystem::path writeSolveRecord(const Session& session, const CalibrationResult& result,
                                       const QualityGates& gates, const std::string& source);

}  // namespace spancal::daemon
