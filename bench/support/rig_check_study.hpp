#pragma once
// What the two rig-check studies (study_check: method R, study_check_line: method L) share: the
// six movement axes of a camera, the grid of movement sizes along each, moving a camera's pose
// along one, the count of checks that detected each grid point, and the false-alarm tally of
// the unmoved rig with its table row.
#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "calib/check/rig_check.hpp"
#include "calib/core/extrinsics.hpp"

#include "bench/support/command_line.hpp"

namespace spancal::study {

// The options both studies take: --rigs (seeded rigs), --checks (blocks of check placements per
// rig), --noise (grey levels), --blur (px), --seed (of the first rig).
struct RigStudyOptions {
  int rigs = 4, checks = 1;
  double noise = 1, blur = 0.7;
  unsigned long seed = 1;
};
CommandLine& addRigStudyOptions(CommandLine& cl, RigStudyOptions& o);

// Axes 0-2: rotation about base x y z (arcsec); 3-5: translation along base x y z (mm).
constexpr int kMovementAxes = 6;
extern const char* const kAxisName[kMovementAxes];  // "rotation about x (″)", ...
inline bool isRotationAxis(int axis) { return axis < 3; }

// Movement sizes along `axis`: from 0.25″ or 0.001 mm up in steps of ×1.2, below the axis's
// limit (rotation_limit_arcsec or translation_limit_mm).
std::vector<double> movementGrid(int axis, double rotation_limit_arcsec,
                                 double translation_limit_mm);

// The movement as a 6-vector in the order of the change test: rotation (rad), translation (mm).
Eigen::Matrix<double, 6, 1> axisMovement(int axis, double magnitude);
// T_base_cam moved by `magnitude` along `axis` (rotation applied in the base frame).
Pose movedAlongAxis(const Pose& T_base_cam, int axis, double magnitude);
// The solution with `camera`'s T_base_cam moved so (the solution is copied; `camera` must be in
// it).
ExtrinsicsSolution withCameraMoved(const ExtrinsicsSolution& s, const std::string& camera, int axis,
                                   double magnitude);

// How many checks detected the moved camera at each grid point of each axis.
class MovementDetections {
 public:
  void add(int axis, size_t grid_index, bool detected) { count_[axis][grid_index] += detected; }
  // The smallest grid value detected in ≥ 95 % of `checks` (-1: none, or no checks).
  double smallestDetected(int axis, const std::vector<double>& grid, int checks) const;

 private:
  std::map<int, std::map<size_t, int>> count_;  // [axis][grid index] -> checks that detected it
};

// One table cell of smallestDetected: " 1.2 |" (rotation), " 0.012 |", " not within the grid |".
void printSmallestDetectedCell(int axis, double smallest);

// Verdicts on the unmoved rig at one false-alarm rate and one check size.
struct VerdictTally {
  int checks = 0, moved = 0, misfits = 0, cannot_tell = 0;
  void add(CheckVerdict v);
};
// The false-alarm table: its header (naming the check-size column) and one row per tally.
void printFalseAlarmHeader(const char* check_size_column);
void printFalseAlarmRow(double alpha, int check_size, const VerdictTally& t);

}  // namespace spancal::study
