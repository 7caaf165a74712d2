#include "calib/optim/weighted_passes.hpp"

#include <algorithm>
#include <cmath>

namespace spancal {

WeightedPassesResult runWeightedPasses(double start_sigma_px,
                                       const std::function<double(double)>& pass) {
  WeightedPassesResult r;
  r.sigma_px = std::max(start_sigma_px, kWeightedPassSigmaFloorPx);
  for (r.passes = 1;; ++r.passes) {
    r.sigma0_px = std::max(pass(r.sigma_px), kWeightedPassSigmaFloorPx);
    if (std::abs(r.sigma0_px / r.sigma_px - 1) < kWeightedPassSettle ||
        r.passes == kMaxWeightedPasses)
      return r;
    r.sigma_px = r.sigma0_px;
  }
}

}  // namespace spancal
