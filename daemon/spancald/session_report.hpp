#pragma once
// The calibration report of one recorded session (calib/report, docs/report.md), with the
// daemon's own quality gates: what `spancal report SESSION_DIR` writes and what the service
// writes into every session it solved. The report is built from the calibration's result
// (calib/pipeline/calibration_method.hpp); the service passes the one it solved, so nothing is
// solved twice.
#include <filesystem>
#include <optional>
#include <string>

#include "calib/pipeline/calibration_method.hpp"
#include "calib/report/report_model.hpp"
#include "daemon/spancald/quality_gates.hpp"

namespace spancal::daemon {

struct SessionReportOptions {
  std::filesystem::path out;                       // default: <session>/report.html
  std::optional<std::filesystem::path> previous;   // extrinsics.json to diff against
  QualityGates gates;                              // the limits the report judges by
  std::string gates_source = "spancald defaults";  // where they came from (shown)
  bool leave_one_out = true;
  bool images = true;
};

// The report of `session` calibrated as `result`: evaluates the gates, takes the committed
// revision from the session's result.json (a daemon record) and writes the HTML file. Returns
// the report model.
report::CalibrationReport writeSessionReport(const Session& session,
                                             const CalibrationResult& result,
                                             const SessionReportOptions& options);
// What the gates need of a calibration: leave-one-out and the model fit.
SolveDiagnostics diagnosticsOf(const CalibrationResult& result);

// Loads and calibrates the session (`spancal report DIR`), then as above. Throws InputError /
// SolveError with the session's path when it cannot be read or solved.
report::CalibrationReport writeSessionReport(const std::filesystem::path& session_dir,
                                             const SessionReportOptions& options);

}  // namespace spancal::daemon
