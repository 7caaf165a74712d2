#pragma once
// Checks of a method-R solution.
//
// Reverse calculation (Wu et al. 2018, sec. 4.3, Fig. 5): every circle seen by two cameras at
// two groups is reconstructed in the base frame from each camera's own step-1 pose and its
// extrinsics; the distance between the two reconstructions should equal the rod offset
// |W_b − W_a|. NOTE: with one placement and the closed form this is zero by construction
// (the alignment fits exactly these points) — a self-consistency figure, like the paper's
// "≤ 0.002 mm", not an accuracy. With several placements or the joint fit it measures how
// well one set of extrinsics explains every placement.
//
// Leave-one-placement-out: re-adjust without placement p, then predict each view of p from the
// other views of p (rod pose fitted to them with the re-adjusted extrinsics fixed) and report
// the prediction RMS in px; also how far the extrinsics move without p. Data not used in the fit.
// The re-adjustment starts from the full joint solution (refineRodJointFrom: its extrinsics, the
// kept placements' rod poses, its refined inputs), not from the closed form: the same minimum,
// reached in a few iterations instead of a whole solve (bench/pipeline/bench_solve_scaling
// compares both on its sessions; docs/performance.md). The placements run in parallel on
// RodSolveOptions::threads threads, with results bit-identical to one thread.
#include <string>
#include <vector>

#include "calib/rod/rod_solver.hpp"

namespace spancal {

struct ReverseCheckPair {
  int placement = 0;
  std::string camera_a, camera_b;
  double expected_mm = 0;  // |offset_b − offset_a|
  int points = 0;          // circles seen in both views
  double mean_deviation_mm = 0, rms_deviation_mm = 0, max_abs_deviation_mm = 0;
};

// One entry per placement and pair of cameras at different groups with >= 1 common circle.
std::vector<ReverseCheckPair> reverseCalculation(const RodInput& input, const RodSolution& sol);

struct LeaveOneOutView {
  std::string camera;
  int points = 0;
  double rms_px = 0, max_px = 0;  // prediction residual of this view
};
struct LeaveOneOutShift {
  std::string camera;
  double rotation_arcsec = 0, translation_mm = 0;  // re-solved vs full T_base_cam
};
struct LeaveOneOutPlacement {
  int placement = 0;
  std::string skipped;  // non-empty: why this placement could not be checked
  std::vector<LeaveOneOutView> predictions;
  std::vector<LeaveOneOutShift> shifts;  // non-base cameras
};
struct LeaveOneOutReport {
  std::vector<LeaveOneOutPlacement> placements;
  int predicted_points = 0;
  double prediction_rms_px = 0;  // over every predicted circle
  double max_shift_arcsec = 0, max_shift_mm = 0;
};

// Where each re-adjustment starts: the full solution (the default), or the whole solve from the
// closed form without the placement (the exact re-solve; the benchmark and tests compare the
// two).
enum class LeaveOneOutStart { FullSolution, ClosedForm };

// Needs >= 2 placements. A placement with a single view, or whose removal disconnects a
// camera, is reported as skipped with the reason. `full` is the solution on all placements.
LeaveOneOutReport leaveOnePlacementOut(const RodInput& input, const RodSolution& full,
                                       const RodSolveOptions& options = {},
                                       LeaveOneOutStart start = LeaveOneOutStart::FullSolution);

}  // namespace spancal
