#pragma once
// The calibration report as one self-contained HTML file: summary with the quality gates,
// extrinsics with 1σ, rig views, the method's check, the diff against the previous
// calibration, per-camera residual plots and coverage, per-placement residuals and
// leave-one-out. Plots are inline SVG, images inline PNG (data: URIs): no network, no files
// beside it. The document is well-formed XHTML (parses as XML), so tests check it strictly.
// Numbers a reader (or a test) looks up carry data-key attributes (docs/report.md).
#include <filesystem>
#include <string>

#include "calib/report/report_model.hpp"

namespace spancal::report {

std::string renderHtml(const CalibrationReport& report);
// The report's CSS, for other pages in its style (the rig check's, calib/check/check_report.hpp).
std::string styleSheet();
// Writes renderHtml() atomically to `file`.
void writeHtml(const std::filesystem::path& file, const CalibrationReport& report);

}  // namespace spancal::report
