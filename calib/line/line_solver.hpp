#pragma once
// Method L end to end, from per-view detections to extrinsics (Liu, Zhang, Wei 2008):
// completion of every view (line_map.hpp), the linear solution of each camera against the
// base camera (line_linear.hpp; a camera that shares fewer than 2 placements with the base is
// chained through others: calib/optim/camera_chain.hpp's shortest chains), then bundle adjustment
// (line_bundle.hpp), either the paper's pair-wise scheme (each camera with the base camera alone,
// section 2.6) or one joint adjustment of every camera and every placement seen by two or more
// cameras.
#include <string>
#include <vector>

#include "calib/core/extrinsics.hpp"
#include "calib/line/line_bundle.hpp"
#include "calib/line/line_linear.hpp"
#include "calib/line/line_types.hpp"

namespace spancal {

enum class LineScheme {
  Joint,           // every camera and placement in one adjustment (default)
  PairwiseToBase,  // the paper: each camera against the base camera on their common placements
};

struct LineSolveOptions {
  std::string base_camera;  // empty: the first camera of the input
  LineScheme scheme = LineScheme::Joint;
  LineLinearOptions linear;  // completion method, degeneracy thresholds
  LineBundleOptions bundle;  // robust loss, iterations
};

struct LineSolveReport {
  ExtrinsicsSolution linear;             // method "L-linear", no covariance
  ExtrinsicsSolution adjusted;           // "L-bundle" (joint) or "L-pairwise"
  std::vector<BarPlacement> placements;  // adjusted, base frame (joint: all; pair-wise: the
                                         // adjustment of the camera that saw it last)
  // The inputs as the adjustment left them (input.uncertainty; issue 12) and the error budget
  // per non-base camera. Pair-wise: each camera's own pair (the base camera's refinement
  // differs per pair and is not reported).
  LineRefinedInputs refined;
  std::vector<ErrorBudget> budget;
  // Joint scheme: the joint covariance of the adjustment (line_bundle.hpp). Pair-wise: empty
  // (the pairs are adjusted apart, their cross blocks are never formed).
  JointCovariance joint_covariance;
};

// Throws InputError for malformed input (unknown camera, duplicate view or point, point off
// the bar, bad intrinsics) and SolveError when the data cannot determine the answer (too few
// points or placements, degenerate placements), naming camera and placement.
LineSolveReport solveLineDetailed(const LineSolveInput& input,
                                  const LineSolveOptions& options = {});
ExtrinsicsSolution solveLine(const LineSolveInput& input, const LineSolveOptions& options = {});

// The solution's T_base_cam by camera name.
std::map<std::string, Pose> posesOf(const ExtrinsicsSolution& solution);

}  // namespace spancal
