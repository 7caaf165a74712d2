#pragma once
// Method L from a session's detections to extrinsics: refused views reported with the reason,
// solve (linear, then the bundle adjustment of every camera and placement), and the
// leave-one-placement-out check.
#include <memory>
#include <string>
#include <vector>

#include "calib/io/session.hpp"
#include "calib/line/line_checks.hpp"
#include "calib/line/line_detector.hpp"
#include "calib/line/line_gate.hpp"
#include "calib/line/line_solver.hpp"
#include "calib/pipeline/session_detection.hpp"

namespace spancal {

struct LinePipelineOptions {
  LineSolveOptions solver;
  bool leave_one_out = true;
  // Threads for the leave-one-out re-solves and, from disk, the views' decoding and detection
  // (0: every core; calib/core/parallel.hpp). The result is the same on any number.
  int threads = 0;
};

struct LinePipelineResult {
  SessionDetections detections;  // every view, refused ones with the reason
  LineSolveInput input;
  LineSolveReport report;  // linear and adjusted solutions
  LeaveOneOutCheck leave_one_out;
  LineGate gate;  // the model-fit gate of the adjusted solution (line_gate.hpp)
};

// What the session says of the inputs' accuracy (intrinsics files' covariance, else the
// `tolerances` intrinsics_sigma; bar_scale_sigma; docs/session-format.md).
LineUncertainty lineUncertaintyOf(const Session& session);
// The session's bar at its temperature: spacing and diameters scaled by 1 + α·ΔT
// (`tolerances` temperature_difference_k, bar_expansion_per_k); the nominal bar without it.
BarTargetConfig lineTargetOf(const Session& session);

// Method L's detector (the bar, built once): CalibrationMethod::detector() for L.
std::unique_ptr<ViewDetector> makeBarViewDetector(const BarTargetConfig& bar);

// Throws InputError (session; detections that are not the session's views) or SolveError (what
// is left cannot determine the extrinsics; the message names the camera and lists its refused
// views).
LinePipelineResult solveLineSession(const Session& session, const SessionDetections& detections,
                                    const LinePipelineOptions& options = {});
// The same from the images on disk (detectSession with the session's intrinsics first); throws
// InputError for an unreadable image too.
LinePipelineResult solveLineSession(const Session& session,
                                    const LinePipelineOptions& options = {});

}  // namespace spancal
