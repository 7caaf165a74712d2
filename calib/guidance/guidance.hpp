#pragma once
// Operator guidance while a session runs: is the placement just taken good, and what is still
// missing for a well-conditioned solve. Pure functions: detections (and, where known, the
// target's pose in each camera) in, findings with a reason a person can act on out. The daemon
// wires these into its status; `spancal focus` uses the image figures (sharpness, exposure).
// Rules and thresholds, and why: docs/report.md.
#include <Eigen/Core>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "calib/core/pose.hpp"

namespace spancal::guidance {

// Limits of the rules; defaults argued in docs/report.md.
struct GuidanceLimits {
  int min_points = 20;                    // detected points a view needs to count
  double max_obliquity_deg = 50;          // target normal vs viewing ray
  double max_edge_sigma_px = 1.5;         // blur (Gaussian σ of an edge) above this: blurred
  double min_rotation_change_deg = 5;     // a placement closer than this in attitude…
  double min_translation_change_mm = 30;  // …and this in position is too close
  double min_image_shift_px = 25;       // without poses: RMS shift of the same points in the image
  int grid = 3;                         // coverage grid (grid × grid cells per image)
  double min_attitude_spread_deg = 10;  // attitudes of all placements should span this
  // While the intrinsics are refined (a stated 1σ, issue 12), method R's plate must also turn
  // about the rod: that is what makes them observable (docs/accuracy.md, "Which placements
  // make the intrinsics observable"). roll_axis_target: the rod's direction in the target
  // frame; unset (method L, or intrinsics held as given): no such rule.
  std::optional<Eigen::Vector3d> roll_axis_target;
  double min_roll_spread_deg = 30;  // the turns about the rod should span this (docs/report.md)
  // The same for method L's bar: while its cameras' intrinsics are refined, the bar's direction
  // in each camera's image should span min_bar_turn_spread_deg (measured: docs/accuracy.md,
  // "Which bar placements make the intrinsics observable").
  bool bar_turn_rule = false;
  double min_bar_turn_spread_deg = 35;
};

// One camera's view of one placement, as the detector and (optionally) a pose fit saw it.
struct ViewObservation {
  std::string camera;
  int width = 0, height = 0;  // image size, px
  bool found = false;
  std::string detector_reason;             // why the detector refused the image (when !found)
  std::vector<int> ids;                    // detected point ids
  std::vector<Eigen::Vector2d> points_px;  // their image positions (same order as ids)
  std::optional<Pose> T_cam_target;        // planar target pose (Z = plate normal), when fitted
  std::optional<double> edge_sigma_px;     // blur figure of the image (measureSharpness)
};

struct PlacementObservation {
  int placement = 0;
  std::vector<ViewObservation> views;
};

enum class FindingKind { NotSeen, TooFewPoints, TooOblique, Blurred, TooClose, Missing };
std::string toString(FindingKind k);

struct Finding {
  FindingKind kind = FindingKind::NotSeen;
  std::string camera;  // empty: the placement as a whole
  double value = 0, limit = 0;
  std::string reason;  // one sentence for the operator
};

struct PlacementAssessment {
  bool accept = true;  // no finding
  std::vector<Finding> findings;
  // Per camera of the expected list: figures measured (NaN when not measurable).
  struct ViewFigures {
    std::string camera;
    int points = 0;
    double obliquity_deg = 0;  // NaN without a pose
    double edge_sigma_px = 0;  // NaN without a figure
  };
  std::vector<ViewFigures> views;
  // The closest earlier placement and how close (rotation deg, translation mm, image shift px).
  int closest_placement = -1;
  double closest_rotation_deg = 0, closest_translation_mm = 0, closest_image_shift_px = 0;
  std::string summary() const;  // "good" or the reasons joined by "; "
};

// `expected`: the cameras that should see the target in this placement (method R: those of
// the pin group; method L: the pair). Earlier placements are the accepted ones only.
PlacementAssessment assessPlacement(const PlacementObservation& current,
                                    const std::vector<PlacementObservation>& accepted,
                                    const std::vector<std::string>& expected,
                                    const GuidanceLimits& limits = {});

// Angle between the plate normal and the ray to the target origin, degrees (0 = face on).
double obliquityDeg(const Pose& T_cam_target);

// Coverage of the accepted placements in one camera: points per grid cell (row-major, top row
// first), the cells still empty, and the spread of the target attitudes.
struct CameraCoverage {
  std::string camera;
  int grid = 3;
  std::vector<int> counts;               // grid × grid
  std::vector<std::string> empty_cells;  // "top left", "middle centre", …
  double attitude_spread_deg = 0;        // largest angle between two placements' attitudes
  bool attitude_from_pose = false;       // else from the image direction of the points
  // The turns about the rod (GuidanceLimits::roll_axis_target) over the placements with a pose:
  // largest minus smallest, degrees; NaN when not assessed.
  double roll_spread_deg = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::string> hints;  // what to do next, for the operator
};
struct CoverageReport {
  std::vector<CameraCoverage> cameras;
  bool complete = true;            // no hint
  std::vector<std::string> hints;  // all cameras' hints, camera named
};
// cameras: names with image sizes (width, height) — from the session's intrinsics.
struct CameraFrame {
  std::string camera;
  int width = 0, height = 0;
};
CoverageReport assessCoverage(const std::vector<PlacementObservation>& accepted,
                              const std::vector<CameraFrame>& cameras,
                              const GuidanceLimits& limits = {});
// The turn about the rod: with the rod's direction roll_axis_target (GuidanceLimits) and every
// accepted view's plate pose, the spread of the plate's turns about the rod per camera
// (CameraCoverage::roll_spread_deg of `coverage`, filled in), and while it is below
// min_roll_spread_deg a hint naming the cameras and the turn to make ("turn the plate about the
// rod by about ±15° on the next placements"), added to `coverage`. Nothing without the axis.
void assessRollSpread(const std::vector<PlacementObservation>& accepted_with_pose,
                      const GuidanceLimits& limits, CoverageReport& coverage);

// Method L (bar_turn_rule): per camera the spread of the bar's direction in the image over the
// accepted views (CameraCoverage::attitude_spread_deg, as assessCoverage measures it without
// poses), and while some camera's is below min_bar_turn_spread_deg a hint naming them and the
// turn and the tilt in depth to make, added to `coverage`.
void assessBarTurnSpread(const GuidanceLimits& limits, CoverageReport& coverage);

// The turn about `axis` (unit, target frame) from attitude R_a to R_b (target to camera, or to
// base): the twist of R_aᵀ·R_b about the axis (swing-twist decomposition), degrees, (−180, 180].
double twistDeg(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b,
                const Eigen::Vector3d& axis);
// Largest minus smallest turn about `axis` of the attitudes, each from the first; 0 for fewer
// than 2.
double rollSpreadDeg(const std::vector<Eigen::Matrix3d>& attitudes, const Eigen::Vector3d& axis);

// The grid cell (row-major) of a pixel, and its name ("top left" … "bottom right" for 3×3,
// "row r col c" otherwise).
int gridCell(const Eigen::Vector2d& px, int width, int height, int grid);
std::string cellName(int cell, int grid);

}  // namespace spancal::guidance
