#pragma once
// Builds the report model (report_model.hpp) of a solved session from its result record
// (calib/io/result_record.hpp) and nothing else of the solve: the residuals, per camera and per
// placement figures, leave-one-out and the method's own check (R: the paper's reverse
// calculation; L: the paper's distance check) are the solver's, computed with the inputs as the
// adjustment left them (refined intrinsics and target scale). The session gives what the record
// does not hold: the placements' order for the guidance replay and the images for the
// thumbnails. The quality gates and the diff against a previous calibration are added by the
// caller (they need limits and a file it chooses).
#include <optional>

#include "calib/io/extrinsics_file.hpp"
#include "calib/io/result_record.hpp"
#include "calib/io/session.hpp"
#include "calib/report/report_model.hpp"

namespace spancal::report {

struct ReportOptions {
  bool images = true;                 // embed a downscaled image per camera
  int image_width_px = 360;           // width of that image
  guidance::GuidanceLimits guidance;  // coverage grid; min_points as the method counts a view
};

// Throws InputError when the record names a camera the session has not, or an image that
// exists cannot be read. An image no longer there (removed after the solve) is named in the
// notes and the camera shown without one.
CalibrationReport buildReport(const Session& session, const ResultRecord& record,
                              const ReportOptions& options = {});

// How far each camera of `current` moved from `previous` (cameras missing in `previous` are
// listed with in_previous = false).
PreviousDiff diffExtrinsics(const ExtrinsicsSolution& previous, const ExtrinsicsMetadata& meta,
                            const std::string& source, const ExtrinsicsSolution& current);

// A PNG (8-bit, at most `width_px` wide) of an 8- or 16-bit image, for embedding.
std::vector<unsigned char> thumbnailPng(const cv::Mat& image, int width_px);

}  // namespace spancal::report
