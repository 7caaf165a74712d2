#pragma once
// Builds the report model (report_model.hpp) of a solved session: per-point residuals of the
// final solution, per camera and per placement figures, leave-one-out, the method's own check
// (R: the paper's reverse calculation; L: the paper's distance check), coverage, the rig's
// target outlines and a small image per camera. The quality gates and the diff against a
// previous calibration are added by the caller (they need limits and a file it chooses).
#include <optional>

#include "calib/io/extrinsics_file.hpp"
#include "calib/io/session.hpp"
#include "calib/pipeline/line_pipeline.hpp"
#include "calib/pipeline/rod_pipeline.hpp"
#include "calib/report/report_model.hpp"

namespace spancal::report {

struct ReportOptions {
  bool images = true;                                    // embed a downscaled image per camera
  int image_width_px = 360;                              // width of that image
  CentreModel centre_model = CentreModel::AreaCentroid;  // method R: as the solve used
  guidance::GuidanceLimits guidance;                     // coverage grid
  // Method L's distance check, when no point is measured by two cameras: each camera's bar
  // image is completed (the paper's eq. 1) this many points beyond the ones it saw.
  int bar_completion_points = 4;
};

CalibrationReport buildRodReport(const Session& session, const RodPipelineResult& result,
                                 const ReportOptions& options = {});
CalibrationReport buildLineReport(const Session& session, const LinePipelineResult& result,
                                  const ReportOptions& options = {});

// How far each camera of `current` moved from `previous` (cameras missing in `previous` are
// listed with in_previous = false).
PreviousDiff diffExtrinsics(const ExtrinsicsSolution& previous, const ExtrinsicsMetadata& meta,
                            const std::string& source, const ExtrinsicsSolution& current);

// Method L views completed by the 1-D projective map through each view's own points (the
// paper's eq. 1) to `extend` points beyond its first and last; `added` counts the new points.
std::vector<TargetView> completedBarViews(const BarTarget& target, const Session& session,
                                          const std::vector<TargetView>& views, int extend,
                                          int* added = nullptr);

// A PNG (8-bit, at most `width_px` wide) of an 8- or 16-bit image, for embedding.
std::vector<unsigned char> thumbnailPng(const cv::Mat& image, int width_px);

}  // namespace spancal::report
