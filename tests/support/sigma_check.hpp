#pragma once
// End-to-end tests judge a committed camera against the truth in units of its own 1σ (issue 21),
// not against absolute limits ~50σ wide: error ≤ k·σ, σ the 3-D norm of the camera's 1σ
// (√trace of the rotation or translation block of its covariance). For an honest Gaussian error
// P(|e| > kσ) is at most the one-axis P(|z| > k) (all variance along one axis; less when it is
// spread), 5.7·10⁻⁷ at k = 5 — so k = 5 leaves room for the rendered images' model error (the
// error up to 2× its 1σ, docs/accuracy.md) and still fails a wrong solution. A 1σ inflated to
// hide an error would pass that, so the 1σ itself must also lie within a band of what this rig
// gives (each test states its band and where it comes from).
#include <cstdio>
#include <sstream>
#include <string>

#include "calib/core/extrinsics.hpp"
#include "calib/core/pose.hpp"

namespace spancal::testing {

struct SigmaLimits {
  double k = 5;  // error ≤ k·σ
  // The 1σ (3-D norm) expected of this rig, as a band.
  double min_mm = 0, max_mm = 0;
  double min_arcsec = 0, max_arcsec = 0;
};

// "" when camera c's error against `truth` is within k·σ and its 1σ within the band; else what
// is wrong, naming the camera.
inline std::string errorBeyondSigma(const Pose& truth, const CameraExtrinsics& c,
                                    const SigmaLimits& l) {
  const PoseDifference e = poseDifference(truth, c.T_base_cam);
  const double s_mm = c.sigma_translation_mm.norm(), s_arcsec = c.sigma_rotation_arcsec.norm();
  std::printf("%s: error %.4f mm (%.2fσ of %.4f mm), %.2f arcsec (%.2fσ of %.2f arcsec)\n",
              c.camera.c_str(), e.translation_mm, e.translation_mm / s_mm, s_mm, e.rotation_arcsec,
              e.rotation_arcsec / s_arcsec, s_arcsec);
  std::fflush(stdout);
  std::ostringstream why;
  if (!(e.translation_mm <= l.k * s_mm))
    why << c.camera << ": translation error " << e.translation_mm << " mm beyond " << l.k
        << "σ (1σ " << s_mm << " mm); ";
  if (!(e.rotation_arcsec <= l.k * s_arcsec))
    why << c.camera << ": rotation error " << e.rotation_arcsec << " arcsec beyond " << l.k
        << "σ (1σ " << s_arcsec << " arcsec); ";
  if (!(s_mm >= l.min_mm && s_mm <= l.max_mm))
    why << c.camera << ": translation 1σ " << s_mm << " mm outside the expected [" << l.min_mm
        << ", " << l.max_mm << "] mm; ";
  if (!(s_arcsec >= l.min_arcsec && s_arcsec <= l.max_arcsec))
    why << c.camera << ": rotation 1σ " << s_arcsec << " arcsec outside the expected ["
        << l.min_arcsec << ", " << l.max_arcsec << "] arcsec; ";
  return why.str();
}

}  // namespace spancal::testing
