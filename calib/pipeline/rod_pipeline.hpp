#pragma once
// Method R from a session's detections to extrinsics: refuse views with the reason, assemble
// the rod problem, solve closed form then jointly, and run the checks. No output is written here
// (the caller decides whether the result is good enough to write). Leave-one-out's placements
// (and, from disk, the views' detection) run on options.solver.threads threads
// (calib/core/parallel.hpp), with the result of one thread.
#include <memory>
#include <string>
#include <vector>

#include "calib/detect/circle_grid_detector.hpp"
#include "calib/io/session.hpp"
#include "calib/pipeline/session_detection.hpp"
#include "calib/rod/rod_checks.hpp"
#include "calib/rod/rod_gate.hpp"
#include "calib/rod/rod_solver.hpp"

namespace spancal {

struct RodPipelineOptions {
  RodSolveOptions solver;
  bool leave_one_out = true;
};

struct RodPipelineResult {
  SessionDetections detections;  // every view, refused ones with the reason
  RodInput input;                // the problem as solved (refused views left out)
  RodSolution closed_form;
  RodSolution joint;
  // The paper's reverse calculation of the joint solution, with the refined intrinsics, plate
  // scale and rod offsets (each view's own plate pose re-fitted with them).
  std::vector<ReverseCheckPair> reverse;
  LeaveOneOutReport leave_one_out;  // empty with a single placement
  RodGate gate;                     // the model-fit gate of the joint solution
};

// Method R's detector (the circle grid, built once): CalibrationMethod::detector() for R.
std::unique_ptr<ViewDetector> makeGridViewDetector(const CircleGridTargetConfig& grid);

// Throws InputError (session; detections that are not the session's views) or SolveError (too
// little usable data, naming the camera and placement); refused views are reported, not fatal,
// unless what is left cannot determine the extrinsics.
RodPipelineResult solveRodSession(const Session& session, const SessionDetections& detections,
                                  const RodPipelineOptions& options = {});
// The same from the images on disk (detectSession with the session's intrinsics first); throws
// InputError for an unreadable image too.
RodPipelineResult solveRodSession(const Session& session, const RodPipelineOptions& options = {});

// The solver input of a session without observations: cameras, target, rod (groups resolved
// by name). targetViewsOf() gives the views.
RodInput rodInputFromSession(const Session& session);

// What the session says of the inputs' accuracy (intrinsics files' covariance, else the
// `tolerances` intrinsics_sigma; rod offsets, plate scale and temperature, docs/session-format.md).
// Applies the temperature difference to the nominal rod offsets and target of `input`.
RodUncertainty rodUncertaintyOf(const Session& session, RodInput& input);

}  // namespace spancal
