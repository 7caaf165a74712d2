#pragma once
// The weighted passes of an adjustment with stated input uncertainty (issue 12; methods R and
// L, rod_solver.hpp and line_bundle.hpp): the image residuals are weighted by 1/σ_d² next to
// priors whitened by their stated σ, σ_d the images' own residual scale. σ_d is not known before
// the fit, so the adjustment is run again with the σ0 the previous pass left until the two
// agree: a fixed-point iteration on the one weight of the images (the priors keep theirs). At
// the fixed point the image part of H⁻¹ is at the data's own noise and the priors' part at
// their stated σ (docs/accuracy.md, "the weighting σ the fit's own").
#include <functional>

namespace spancal {

// Settled: σ0 of a pass within 2 % of the σ_d it was weighted with; the image part of the
// covariance scales as σ_d², so it is then within ~4 % of the fixed point's. (Leave-one-out's
// warm start and the closed form's stop at slightly different weights within this band:
// docs/performance.md.)
inline constexpr double kWeightedPassSettle = 0.02;
// At most this many passes. From the unweighted fit's σ0 the passes settle in 1-3 on the
// studies' sessions (docs/accuracy.md); the bound ends a case that does not (a σ0 inflated by a
// misfit the priors cannot absorb), leaving it to the model-fit gate.
inline constexpr int kMaxWeightedPasses = 6;
// σ_d is never taken below this (px): noise-free data would give σ0 = 0 and a weight 1/0.
inline constexpr double kWeightedPassSigmaFloorPx = 1e-6;

struct WeightedPassesResult {
  int passes = 0;        // passes run (1..kMaxWeightedPasses)
  double sigma_px = 0;   // σ_d the last pass was weighted with (≥ the floor)
  double sigma0_px = 0;  // σ0 the last pass returned (floored)
};

// Runs `pass(σ_d)` (one adjustment with the image residuals weighted by 1/σ_d², returning the
// fit's own σ0 in px) from σ_d = start_sigma_px until σ0 settles or kMaxWeightedPasses have
// run. The caller keeps what the last pass left (its problem, solution, refined inputs).
WeightedPassesResult runWeightedPasses(double start_sigma_px,
                                       const std::function<double(double sigma_px)>& pass);

}  // namespace spancal
