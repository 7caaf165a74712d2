#pragma once
// Internal to calib/detect: half-resolution segmentation (local min/max threshold, connected
// components) shared by detectBlobs and the circle-grid detector's stage timing.
#include <opencv2/core.hpp>

#include <vector>

#include "calib/detect/blob.hpp"
#include "calib/detect/blob_measure.hpp"

namespace spancal::detail {

struct Segmentation {
  double full_scale = 255;
  cv::Mat tile_threshold;            // CV_32F per tile; +-FLT_MAX where the neighbourhood is flat
  cv::Mat labels, stats, centroids;  // cv::connectedComponentsWithStats at half resolution
  int components = 0;
  double thresholdAtHalf(double x, double y) const;
};

Segmentation segment(const cv::Mat& image, Polarity polarity, const BlobOptions& options);
std::vector<BlobSeed> seeds(const Segmentation& s, const BlobOptions& options);

}  // namespace spancal::detail
