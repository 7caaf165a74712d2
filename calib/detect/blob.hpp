#pragma once
// Solid-disc blobs in a grey image, with sub-pixel centres: the measurement shared by method
// R's circle-grid detector and method L's bar detector.
//
// A blob's centre is the AREA CENTROID of the imaged disc (docs/conventions.md): with the
// pixel's coverage c ∈ [0, 1] of the disc, centre = Σ c·x / Σ c. Gaussian blur preserves it,
// so it is what both estimators below aim at:
//  - GreyMoments: first moments of the coverage recovered from the grey levels on a local
//    window, c = (I − B)/(F − B), with the background B and foreground F fitted as planes
//    (uneven light) on a ring outside and the core inside the rim; pixels in the core count
//    1, pixels beyond the rim band 0, only the band around the rim is measured (so the noise
//    of the flat parts does not enter).
//  - EdgeEllipse: points where the grey profile along rays from the moment centre crosses the
//    mid level (B + F)/2, then a direct least-squares ellipse (Fitzgibbon, Pilu & Fisher 1999,
//    in the numerically stable form of Halíř & Flusser 1998); centre of the ellipse.
// Which is better was measured (bench/detect/detect_accuracy.cpp; figures in the report of
// issue 2 / docs/accuracy.md): over noise 0.5-3 grey levels, blur 0.5-1.5 px, 8 and 16 bit,
// tilts 17° and 46°, gain 0.65-1.35 across the image, both polarities, the edge ellipse has
// the lower RMS error overall (0.0065 px vs 0.0083 px) and wins at noise ≥ 1 and blur ≥ 1;
// the grey moments win at noise 0.5 (0.0026 vs 0.0043 px) and have the smaller systematic
// error on noise-free images (the mid-level contour of a blurred, distorted disc image is not
// quite an ellipse about the area centroid). EdgeEllipse is the default. Both take ~3.9 ms
// per 1282×1026 frame on one loaded core (bench/detect/bench_detect; docs/performance.md):
// the edge ellipse needs one measuring pass where the moments need two, and spends it on the
// rays.
//
// Segmentation: half-resolution image, local threshold midway between the local minimum and
// maximum over tiles (uneven light), 8-connected components.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <limits>
#include <vector>

#include "calib/target/circle_grid_target.hpp"  // Polarity

namespace spancal {

enum class CentreMethod { GreyMoments, EdgeEllipse };

struct BlobOptions {
  CentreMethod method = CentreMethod::EdgeEllipse;
  double min_area_px = 30;       // full-resolution area limits
  double max_area_px = 120000;   // a Ø60 circle at 600 mm is ~25 000 px
  double min_contrast = 0.06;    // |F − B| as a fraction of full scale (255 or 65535)
  double max_diameter_px = 400;  // sets the reach of the local threshold
  int edge_band_px = 5;  // half-width of the measured band around the rim (≥ 0.5 + 3σ_blur)
  int background_ring_px = 4;  // width of the ring where the background plane is fitted
  bool fit_ellipse = true;     // always fit the edge ellipse (shape residual for quality)
};

struct Blob {
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();          // area centroid (px)
  double area_px = 0;                                           // Σ coverage, px²
  Eigen::Matrix2d second_moments_px = Eigen::Matrix2d::Zero();  // central, px² (blur adds σ²I)
  double semi_major_px = 0, semi_minor_px = 0, angle_rad = 0;   // ellipse of equal moments
  double contrast = 0;         // |F − B| at the centre, grey levels
  double noise_sigma = 0;      // RMS residual of the background plane, grey levels
  double centre_sigma_px = 0;  // predicted 1σ of each centre coordinate from the noise
  // Edge ellipse (when fitted): its centre and the RMS distance of the edge points to it;
  // a partly occluded or merged blob shows up as a large residual.
  Eigen::Vector2d ellipse_centre_px = Eigen::Vector2d::Zero();
  double ellipse_residual_px = std::numeric_limits<double>::quiet_NaN();
  double edge_coverage = 0;  // fraction of rays that found the rim (1 for a whole disc)
  double blur_sigma_px = 0;  // blur estimated from the moments (sets the band width)
  double fill = 0;  // area / (π a b) of the moment ellipse: ≈1 for a disc image (1/(1+4σ²/r²))
  cv::Rect bbox_px;
};

// image: CV_8UC1 or CV_16UC1 (InputError otherwise). Polarity::WhiteOnBlack looks for bright
// blobs. A blob whose blurred rim (rim ± 0.5 + 2.5σ_blur) would leave the image is dropped
// (its rim may be cut); the background ring may be clipped.
std::vector<Blob> detectBlobs(const cv::Mat& image, Polarity polarity, const BlobOptions& options);

}  // namespace spancal
