#pragma once
// Has the rig moved? The rig check for method L (the bar target of Liu, Zhang, Wei 2008),
// beyond the paper: one to a few bar placements, each seen by two or more cameras, against the
// committed extrinsics; the intrinsics are held (at the committed camera models, check_inputs.hpp).
//
//   fixed  — the committed T_base_cam held, only the bar of each placement fitted (eq. 7 plus the
//            display's roll, line_bundle.hpp's area-centroid model): its RMS is how well the
//            committed calibration still predicts the images (reported, not tested).
//   free   — the adjustment (Ceres, line_check_fit.hpp) of the change δ_c of every non-base
//            camera together with the bars, δ_c = L_c z_c in the Cholesky factor of the committed
//            covariance given the intrinsics (Σ_c = L_c L_cᵀ; check_inputs.hpp), the image
//            residuals (calib/line/bar_costs.hpp) weighted by each camera's committed residual
//            scale; only cameras linked to the base camera through placements seen together
//            (check_common.hpp, linkedToBase) enter it. A bar is a line:
//            a camera that sees one placement only can turn about that line without changing what
//            it sees (its rotation about the bar is fixed only by the display's tilt, through the
//            area centroids' ~0.01 px bias: ~10⁻¹⁰ of the other directions' information), so the
//            step and the test use the directions the check determines: the eigenvectors of the
//            check's information A_c (in units of the committed information) above 10⁻⁶ of its
//            largest. Two placements at different angles determine all 6.
// Per camera:
//   change  d² = Σ_i λ_i / (1 + λ_i) (v_iᵀ ẑ_c)² over the r_c determined directions: δᵀ (Σ_check +
//           Σ_committed)⁻¹ δ restricted to them, χ²(r_c) for an unmoved camera (the committed error
//           is N(0, I) in z, the check's N(0, A_c⁻¹)); A_c is marginal over the bars and the other
//           cameras;
//   fit     the free fit's residual scale² over the camera's dof share (2·n − its share of each
//           bar's 6 parameters − r_c) against its own scale in the committed calibration:
//           F(ν, ν_ref), as for method R (rig_check.hpp).
// The limits, the false-alarm split and the verdict wording are method R's (rig_check.hpp).
#include "calib/check/rig_check.hpp"
#include "calib/core/extrinsics.hpp"
#include "calib/line/line_types.hpp"

namespace spancal {

// `check`: the check session's bar (at the check's temperature, lineTargetOf), cameras (with
// the committed camera models, checkIntrinsics()) and views. Throws InputError when the check names
// a camera the committed file does not have, the committed file lacks the covariance of a camera
// the check sees, or the bar is malformed; a camera it cannot judge gets "cannot tell" with the
// reason.
RigCheck checkLineRig(const LineSolveInput& check, const ExtrinsicsSolution& committed,
                      const RigCheckOptions& options = {});

}  // namespace spancal
