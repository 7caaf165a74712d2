#pragma once
// Method R from a session on disk to extrinsics: read every image, detect the circle grid,
// refuse views with the reason, assemble the rod problem, solve closed form then jointly, and
// run the checks. The controller of the offline tool and of the daemon; no output is written
// here (the caller decides whether the result is good enough to write). The views' detection and
// leave-one-out's placements run on options.solver.threads threads (calib/core/parallel.hpp),
// with the result of one thread.
#include <string>
#include <vector>

#include "calib/detect/circle_grid_detector.hpp"
#include "calib/io/session.hpp"
#include "calib/rod/rod_checks.hpp"
#include "calib/rod/rod_gate.hpp"
#include "calib/rod/rod_solver.hpp"

namespace spancal {

struct ViewDetectionReport {
  int placement = 0;
  std::string camera;
  std::string image;
  bool found = false;
  std::string reason;  // why the view was refused (empty when found)
  int circles = 0;
  double centre_sigma_px = 0;  // median predicted 1σ of the centres
};

struct RodPipelineOptions {
  CircleGridDetectorOptions detector;
  RodSolveOptions solver;
  bool leave_one_out = true;
};

struct RodPipelineResult {
  std::vector<ViewDetectionReport> detections;
  RodInput input;  // the problem as solved (refused views left out)
  RodSolution closed_form;
  RodSolution joint;
  // The paper's reverse calculation of the joint solution, with the refined intrinsics, plate
  // scale and rod offsets (each view's own plate pose re-fitted with them).
  std::vector<ReverseCheckPair> reverse;
  LeaveOneOutReport leave_one_out;  // empty with a single placement
  RodGate gate;                     // the model-fit gate of the joint solution
};

// Throws InputError (session, images) or SolveError (too little usable data, naming the
// camera and placement); refused views are reported, not fatal, unless what is left cannot
// determine the extrinsics.
RodPipelineResult solveRodSession(const Session& session, const RodPipelineOptions& options = {});

// The solver input of a session without observations: cameras, target, rod (groups resolved
// by name). The daemon, which detects as it goes, fills the views itself.
RodInput rodInputFromSession(const Session& session);
// Throws SolveError naming the first camera with no found view, listing each of its views
// and why it was refused (`what` names the target: "the target", "the bar").
void requireEveryCameraDetected(const Session& session,
                                const std::vector<ViewDetectionReport>& detections,
                                const std::string& what);

// What the session says of the inputs' accuracy (intrinsics files' covariance, else the
// `tolerances` intrinsics_sigma; rod offsets, plate scale and temperature, docs/session-format.md).
// Applies the temperature difference to the nominal rod offsets and target of `input`.
RodUncertainty rodUncertaintyOf(const Session& session, RodInput& input);

// One view's detection as solver observations.
CircleObservations observationsOf(const CircleGridDetection& detection);

}  // namespace spancal
