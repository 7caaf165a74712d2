#pragma once
// Internal to calib/detect: the full-resolution measurement of one segmented blob (both centre
// estimators of blob.hpp).
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

#include "calib/detect/blob.hpp"

namespace spancal::detail {

struct BlobSeed {
  cv::Rect bbox_half;    // bounding box in the half-resolution label image
  int label = 0;         // its label there
  double threshold = 0;  // segmentation threshold near it (grey levels)
};

// Buffers one measurement needs, kept across the blobs of a frame (no allocation per blob).
struct MeasureScratch {
  std::vector<uint8_t> other, cls, other_half;  // window masks (see blob_measure.cpp)
  // The measured band pixels and the background ring pixels, (x, y, I) in window coordinates:
  // the first n_band / n_ring entries (the buffers only grow).
  std::vector<float> band_x, band_y, band_i, ring_x, ring_y, ring_i;
  size_t n_band = 0, n_ring = 0;
  std::vector<float> res, sorted;  // ring residuals, median scratch
  std::vector<double> w;           // ray samples
  std::vector<int8_t> state;
  std::vector<Eigen::Vector2d> pts;  // edge points
  std::vector<int32_t> squares32;    // x² per window column
  std::vector<int64_t> squares64;
};

// image: the full-resolution input (8 or 16 bit); labels: CV_32S half resolution.
// Returns false (blob dropped) when the window leaves the image, the rings are too small to
// fit the levels, the contrast is too low or (EdgeEllipse) no ellipse fits.
bool measureBlob(const cv::Mat& image, const cv::Mat& labels, const BlobSeed& seed,
                 Polarity polarity, const BlobOptions& options, double full_scale,
                 MeasureScratch& scratch, Blob& out);

}  // namespace spancal::detail
