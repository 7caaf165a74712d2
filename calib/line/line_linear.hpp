#pragma once
// Method L's linear solution for one camera pair (Liu, Zhang, Wei 2008, sections 2.2-2.4):
// complete every placement's image in both cameras (line_map.hpp), run the normalised
// eight-point algorithm on the virtual correspondences of all placements together, keep the
// decomposition with the points in front (eq. 4), fix the scale from the bar's known point
// spacing (eq. 5; here by least squares over every point of every placement rather than one
// pair), and read each placement's P_f, alpha, beta off the reconstruction (section 2.4).
//
// Degenerate input is refused with a SolveError saying why: fewer than 2 common
// placements, a design matrix without a unique null vector (the bars are coplanar, e.g. two
// parallel placements, or lie in planes through the baseline), or bars all parallel.
#include <map>
#include <vector>

#include "calib/core/pose.hpp"
#include "calib/line/essential.hpp"
#include "calib/line/line_map.hpp"
#include "calib/line/line_types.hpp"

namespace spancal {

struct LineLinearOptions {
  CompletionMethod completion = CompletionMethod::AllPointFit;
  // Refuse when the second-smallest singular value of the conditioned eight-point design
  // matrix is below this fraction of the largest (no unique E).
  double min_design_conditioning = 1e-3;
  // Refuse when every placement's direction is within this angle of every other's.
  double min_direction_spread_deg = 3.0;
};

// A view completed to every bar point: normalised image of point id k at index k.
struct CompletedView {
  int placement = 0;
  std::string camera;
  LineImageMap map;
  std::vector<Eigen::Vector2d> xn;  // size = target.size()
};

// Throws SolveError naming the camera and placement when fewer than 3 points are visible.
CompletedView completeView(const BarTarget& target, const CameraIntrinsics& intrinsics,
                           const TargetView& view, CompletionMethod method);

struct PairLinearResult {
  Pose T_a_b = Pose::Identity();         // maps camera b into camera a, mm
  std::vector<BarPlacement> placements;  // in camera a's frame, one per common placement
  EightPointResult eight_point;
  double direction_spread_deg = 0;  // largest angle between two placements' bars
};

// views_a / views_b: the completed views of cameras a and b; placements seen by both are used.
PairLinearResult solvePairLinear(const BarTarget& target, const std::vector<CompletedView>& views_a,
                                 const std::vector<CompletedView>& views_b,
                                 const LineLinearOptions& options = {});

// Least-squares bar through triangulated points of one placement: X_k = P_f + s_k d.
BarPlacement fitPlacement(const BarTarget& target, int placement,
                          const std::vector<Eigen::Vector3d>& points_base);

// Triangulates every bar point of one placement from its completed views (>= 2) and fits
// the bar; T_base_cam for every camera named in the views.
BarPlacement placementFromViews(const BarTarget& target, const std::vector<CompletedView>& views,
                                const std::map<std::string, Pose>& T_base_cam);

}  // namespace spancal
