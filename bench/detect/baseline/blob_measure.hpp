// Frozen copy of calib/detect/blob_measure.hpp at commit 64ced65 (before issue 23), moved to
// namespace spancal::baseline: the A/B reference that bench_detect and bench_detect_accuracy time
// and score against the product detector in the same run. Not product code; do not edit.
#pragma once
// Internal to calib/detect: the full-resolution measurement of one segmented blob (both centre
// estimators of blob.hpp).
#include <opencv2/core.hpp>

#include "calib/detect/blob.hpp"

namespace spancal::baseline::detail {

struct BlobSeed {
  cv::Rect bbox_half;    // bounding box in the half-resolution label image
  int label = 0;         // its label there
  double threshold = 0;  // segmentation threshold near it (grey levels)
};

// image: the full-resolution input (8 or 16 bit); labels: CV_32S half resolution.
// Returns false (blob dropped) when the window leaves the image, the rings are too small to
// fit the levels, the contrast is too low or (EdgeEllipse) no ellipse fits.
bool measureBlob(const cv::Mat& image, const cv::Mat& labels, const BlobSeed& seed,
                 Polarity polarity, const BlobOptions& options, double full_scale, Blob& out);

}  // namespace spancal::baseline::detail
