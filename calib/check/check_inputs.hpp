#pragma once
// What a rig check holds fixed, taken from the committed calibration (issue 19; docs/check.md,
// "What the check holds"): each camera's intrinsics are the committed camera model — the
// intrinsics its extrinsics were solved with, refined or as given — and each camera's change is
// tested against the committed covariance given those intrinsics, not the marginal one that
// also counts the intrinsics' uncertainty the check does not re-estimate. Where the check
// session's intrinsics files differ from the committed model, or the committed file predates a
// field, the check says so in its notes (RigCheck::notes), never silently.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "calib/core/camera.hpp"
#include "calib/core/extrinsics.hpp"

namespace spancal {

// A session's intrinsics that differ from the committed model by more than this anywhere in the
// image (projection of the same ray, px) are reported; below it they are the same model written
// twice (the detector's σ is ~0.003 px on the rendered rigs).
inline constexpr double kIntrinsicsDifferenceTolerancePx = 1e-3;

// The largest distance, over a 9×9 grid of `a`'s image, between a pixel and the same ray
// projected by `b` (px). 0 for identical models.
double projectionDifferencePx(const CameraIntrinsics& a, const CameraIntrinsics& b);

struct CheckIntrinsics {
  std::vector<NamedCamera> cameras;  // the session's order, with the intrinsics the check uses
  std::vector<std::string> notes;    // one per camera whose files differ or lack a model
};

// The check's cameras: the committed model of every camera the committed solution carries one
// for (CameraExtrinsics::intrinsics with fx > 0: solutions in memory, refined intrinsics read
// from extrinsics.json), else the session's intrinsics with a note. A camera the committed
// solution does not have keeps the session's (the check refuses it later, naming it).
CheckIntrinsics checkIntrinsics(const std::vector<NamedCamera>& session,
                                const ExtrinsicsSolution& committed);

// The committed covariance a camera's change is tested against: covariance_given_intrinsics,
// else (a file written before it) the marginal covariance, and the camera's name appended to
// `marginal_only` so that the check can say so.
const Eigen::Matrix<double, 6, 6>& committedChangeCovariance(
    const CameraExtrinsics& committed, std::vector<std::string>& marginal_only);

// The note for the cameras committedChangeCovariance fell back for (empty when none).
std::string marginalCovarianceNote(const std::vector<std::string>& marginal_only);

}  // namespace spancal
