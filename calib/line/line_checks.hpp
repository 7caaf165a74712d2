#pragma once
// Checks of a method-L calibration on data it was not fitted to.
//
// - The paper's evaluation (Liu, Zhang, Wei 2008, section 3, Table 3): on new placements, the
//   points seen by two cameras (their points 8-14) are triangulated with the calibrated
//   extrinsics, and the distance of every pair of them is compared with the true distance
//   (|i - j| x spacing); RMS per placement and over all (their figure: 0.041 mm). They picked
//   20 pairs per placement; here all pairs are used (21 for 7 points).
// - Leave-one-placement-out: each placement in turn is left out, the extrinsics adjusted on
//   the rest, the left-out placement's bar fitted with those extrinsics held fixed (with the
//   cameras that saw it only), and its reprojection residual reported: a prediction error,
//   next to the in-sample residual. A placement without which some camera would keep fewer
//   than 2 placements shared with another camera (too few for method L to place it) cannot be
//   left out: it is listed as skipped, with the reason.
#include <map>
#include <string>
#include <vector>

#include "calib/line/line_solver.hpp"

namespace spancal {

struct DistanceCheck {
  struct Placement {
    int placement = 0;
    int pairs = 0;
    double rms_mm = 0;
    double max_abs_mm = 0;
  };
  std::vector<Placement> placements;
  int pairs = 0;
  double rms_mm = 0;  // over all pairs of all placements
};

// views: the new placements' views; a point counts when two or more cameras saw it.
// Throws SolveError when no placement has two points seen by two cameras.
DistanceCheck checkPointDistances(const BarTarget& target, const std::vector<NamedCamera>& cameras,
                                  const std::map<std::string, Pose>& T_base_cam,
                                  const std::vector<TargetView>& views);

struct LeaveOneOutCheck {
  struct Placement {
    int placement = 0;
    double predicted_rms_px = 0;        // left-out placement, extrinsics from the others
    double rotation_change_arcsec = 0;  // largest over cameras, vs the full solution
    double translation_change_mm = 0;
    std::vector<std::string> cameras;  // the cameras that saw it (its prediction uses these)
  };
  struct Skipped {
    int placement = 0;
    std::string reason;
  };
  std::vector<Placement> placements;
  std::vector<Skipped> skipped;  // placements that could not be left out, and why
  double predicted_rms_px = 0;   // over all left-out placements
  double fitted_rms_px = 0;      // in-sample residual RMS of the full solution
};

// report: the full solve of `input` with `options` (its adjusted solution and placements are
// the starting point of each leave-one-out adjustment). max_placements > 0 limits the number of
// placements tried (the first ones, skipped ones included), for quick tests. The placements'
// re-solves run on `threads` threads (0: every core; calib/core/parallel.hpp); the result is
// the same bit for bit on any number.
LeaveOneOutCheck leaveOnePlacementOut(const LineSolveInput& input, const LineSolveOptions& options,
                                      const LineSolveReport& report, int max_placements = 0,
                                      int threads = 0);

}  // namespace spancal
