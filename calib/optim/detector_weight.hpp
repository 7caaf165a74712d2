#pragma once
// The relative weight of a circle in an adjustment whose residual scale is fitted (issue 24):
// the detector's predicted centre 1σ says which centres are measured better — a large near disc
// against a small far one differ 2-3× in a plate held steeply in front of a camera — while its
// absolute level is left to the fit's own residual scale (the detector's σ is 0.65× the scatter
// on rendered images, docs/accuracy.md). Equal weights there gave a translation 1σ 1.5× too
// large.
#include <algorithm>
#include <cmath>
#include <vector>

#include "calib/optim/observation.hpp"

namespace spancal {

// (sigma_ref / the circle's detector σ)², or 1 without a reference or without its σ.
inline double detectorWeight(const CircleObservation& o, double sigma_ref_px) {
  if (!(sigma_ref_px > 0) || !(o.sigma_px > 0)) return 1.0;
  const double r = sigma_ref_px / o.sigma_px;
  return r * r;
}

// The median detector σ of the circles: the reference of detectorWeight(). 0 (equal weights)
// when any circle has none or a non-finite one: a partial weighting would mix two scales.
inline double medianDetectorSigma(const std::vector<const CircleObservations*>& views) {
  std::vector<double> s;
  for (const CircleObservations* v : views)
    for (const auto& o : *v) {
      if (!(o.sigma_px > 0) || !std::isfinite(o.sigma_px)) return 0;
      s.push_back(o.sigma_px);
    }
  if (s.empty()) return 0;
  std::nth_element(s.begin(), s.begin() + static_cast<long>(s.size() / 2), s.end());
  return s[s.size() / 2];
}

}  // namespace spancal
