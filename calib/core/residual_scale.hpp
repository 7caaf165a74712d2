#pragma once
// Each camera's own residual scale in a method-R or joint method-L solution, σ_c = √(SSR_c / ν_c)
// per coordinate, with ν_c its share of the solution's degrees of freedom: 2·n_c observations minus
// its own pose (6, none for the base camera) minus, for every placement it saw, the rod pose's 6
// parameters (the bar's 5 or 6, line_bundle.hpp) split over that placement's cameras in
// proportion to their points. The shares sum to
// the solution's dof (rod_solver.cpp). The rig check (calib/check/rig_check.hpp) tests a check's
// residuals against it: a pooled σ0 hides a camera whose noise is above the others'.
#include "calib/core/extrinsics.hpp"

namespace spancal {

// Fills cameras[].residual_sigma_px / residual_dof from s.views (points, rms_px) for a method-R
// solution ("R-…") or method L's joint one ("L-bundle"); leaves them 0 for another method, a
// camera without views, or ν_c ≤ 0.
void setCameraResidualScales(ExtrinsicsSolution& s);

}  // namespace spancal
