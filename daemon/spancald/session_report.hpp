#pragma once
// The calibration report of one recorded session (calib/report, docs/report.md), with the
// daemon's own quality gates: what `spancal report SESSION_DIR` writes and what the service
// writes into every session it solved. Solves the recorded session again (the report needs
// the pipeline's per-view detail, which the service does not keep), ~1 s.
#include <filesystem>
#include <optional>
#include <string>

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

// Loads and solves the session, evaluates the gates, takes the committed revision from the
// session's result.json (a daemon record) and writes the HTML file. Returns the report model.
// Throws InputError / SolveError with the session's path when it cannot be read or solved.
report::CalibrationReport writeSessionReport(const std::filesystem::path& session_dir,
                                             const SessionReportOptions& options);

}  // namespace spancal::daemon
