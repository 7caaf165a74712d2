#pragma once
// The rig check's report page (check.html beside check.json, docs/check.md): the verdict and
// summary, per camera the change found with its 1σ and its distance against the limit, the fit
// test, and one image per camera from the check. In the calibration report's style and with
// its parts (calib/report: style sheet, XML escaping, numbers, PNG thumbnails), self-contained
// well-formed XHTML; numbers a test looks up carry data-key attributes.
#include <filesystem>
#include <string>

#include "calib/check/check_session.hpp"
#include "calib/io/session.hpp"

namespace spancal {

std::string checkReportHtml(const SessionCheck& check, const Session& session,
                            const std::string& committed_file, int committed_revision);
// Writes checkReportHtml() atomically.
void writeCheckReport(const std::filesystem::path& file, const SessionCheck& check,
                      const Session& session, const std::string& committed_file,
                      int committed_revision);

}  // namespace spancal
