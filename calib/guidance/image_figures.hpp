#pragma once
// Image figures for the operator: how sharp an image is and how it is exposed. Used by the
// placement assessment (blurred) and by `spancal focus` (live focus and exposure aid).
//
// Sharpness: for a step edge of contrast C blurred by a Gaussian of σ, the largest gradient
// is C / (√(2π) σ), so σ = C / (√(2π) g). g is taken at the strongest edges of the image (the
// mean gradient of the top `edge_fraction` of pixels that are local maxima along the gradient),
// C as the spread between dark and bright levels (percentiles). The figure is in pixels and
// independent of the contrast, so one limit serves every exposure. Measured on rendered images
// of known blur in tests/calib/guidance.
#include <opencv2/core.hpp>
#include <string>

namespace spancal::guidance {

struct SharpnessOptions {
  double edge_fraction = 0.1;  // of the edge (non-maximum-suppressed) pixels, strongest first
  double min_contrast_fraction = 0.05;  // of the full scale (255 or 65535) to be measurable
  int min_edge_pixels = 50;
};

struct SharpnessFigure {
  double edge_sigma_px = 0;  // Gaussian σ of the strongest edges, px (smaller = sharper)
  double contrast = 0;       // bright minus dark level, grey levels of the input
  double peak_gradient = 0;  // grey levels per px at the strongest edges
  int edge_pixels = 0;       // edge pixels the figure was taken from
  bool measurable = false;   // false: too little contrast or too few edges to say
  std::string reason;        // why not measurable
};

// Throws InputError for an image that is not 8- or 16-bit single-channel.
SharpnessFigure measureSharpness(const cv::Mat& image, const SharpnessOptions& options = {});

struct ExposureFigure {
  double mean_grey = 0;           // in the input's grey levels
  double mean_fraction = 0;       // mean / full scale
  double saturated_fraction = 0;  // pixels at the top of the scale
  double dark_fraction = 0;       // pixels in the bottom 2 % of the scale
  double bright_level = 0;        // 99.5th percentile, grey levels
  std::string hint;               // "ok", "saturated: shorten exposure", …
};
ExposureFigure measureExposure(const cv::Mat& image);

}  // namespace spancal::guidance
