#pragma once
// Method L from a session on disk to extrinsics: detect the bar in every image (refused views
// reported with the reason), solve (linear, then the bundle adjustment of every camera and
// placement), and the leave-one-placement-out check.
#include <string>
#include <vector>

#include "calib/io/session.hpp"
#include "calib/line/line_checks.hpp"
#include "calib/line/line_detector.hpp"
#include "calib/line/line_gate.hpp"
#include "calib/line/line_solver.hpp"
#include "calib/pipeline/rod_pipeline.hpp"  // ViewDetectionReport

namespace spancal {

struct LinePipelineOptions {
  LineDetectorOptions detector;
  LineSolveOptions solver;
  bool leave_one_out = true;
  // Threads for the views' decoding and detection and the leave-one-out re-solves (0: every
  // core; calib/core/parallel.hpp). The result is the same on any number.
  int threads = 0;
};

struct LinePipelineResult {
  std::vector<ViewDetectionReport> detections;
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

// Throws InputError (session, images) or SolveError (what is left cannot determine the
// extrinsics; the message names the camera and lists its refused views).
LinePipelineResult solveLineSession(const Session& session,
                                    const LinePipelineOptions& options = {});

}  // namespace spancal
