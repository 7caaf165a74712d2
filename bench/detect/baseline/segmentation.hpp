// Frozen copy of calib/detect/segmentation.hpp at commit 64ced65 (before issue 23), moved to
// namespace spancal::baseline: the A/B reference that bench_detect and bench_detect_accuracy time
// and score against the product detector in the same run. Not product code; do not edit.
#pragma once
// Internal to calib/detect: half-resolution segmentation (local min/max threshold, connected
// components) shared by detectBlobs and the circle-grid detector's stage timing.
#include <opencv2/core.hpp>

#include <vector>

#include "bench/detect/baseline/blob_measure.hpp"
#include "calib/detect/blob.hpp"

namespace spancal::baseline::detail {

struct Segmentation {
  double full_scale = 255;
  cv::Mat tile_threshold;            // CV_32F per tile; +-FLT_MAX where the neighbourhood is flat
  cv::Mat labels, stats, centroids;  // cv::connectedComponentsWithStats at half resolution
  int components = 0;
  double thresholdAtHalf(double x, double y) const;
};

Segmentation segment(const cv::Mat& image, Polarity polarity, const BlobOptions& options);
std::vector<BlobSeed> seeds(const Segmentation& s, const BlobOptions& options);

}  // namespace spancal::baseline::detail
