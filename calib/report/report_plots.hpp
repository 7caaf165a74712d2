#pragma once
// The report's plots, each one self-contained SVG (svg.hpp) with axes, labels and units.
// Ids: "<kind>-<camera>" for per-camera plots, "placements", "rig-top", "rig-side".
#include <string>

#include "calib/report/report_model.hpp"

namespace spancal::report {

// Residual vectors (du, dv) as points, equal axes, with the RMS circle.
std::string residualScatterSvg(const CameraSection& c);
// Histogram of residual lengths |r|, with the RMS marked.
std::string residualHistogramSvg(const CameraSection& c);
// The image frame (the camera's image, downscaled, underneath when there is one) with every
// residual drawn as an arrow from the observed point, exaggerated by a stated factor.
std::string residualVectorSvg(const CameraSection& c);
// Where the target was seen: every observed point, coloured by placement, and the point count
// of each coverage-grid cell (empty cells shaded).
std::string coverageSvg(const CameraSection& c);
// Per placement: fitted RMS of each camera's view and the leave-one-out prediction RMS.
std::string placementSvg(const CalibrationReport& r);
// The rig seen from above (x right, z forward: top) or from the side (z right, y down), base
// frame, mm: camera centres, their fields of view, the target placements.
enum class RigView { Top, Side };
std::string rigSvg(const CalibrationReport& r, RigView view);

}  // namespace spancal::report
