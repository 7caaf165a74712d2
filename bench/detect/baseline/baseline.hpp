#pragma once
// The detector as it was at commit 64ced65 (before issue 23's speed work), compiled into the
// benchmarks only from git history (bench/detect/CMakeLists.txt writes its sources into the build
// tree; nothing of it is kept in the source tree): bench_detect times it and bench_detect_accuracy
// scores it in the same run as the product detector, so old and new are compared on the same frames
// under the same load. Same types and options as the product (calib/detect/blob.hpp,
// circle_grid_detector.hpp).
#include <optional>
#include <vector>

#include "calib/detect/blob.hpp"
#include "calib/detect/circle_grid_detector.hpp"
#include "calib/detect/ellipse_fit.hpp"

namespace spancal::baseline {

std::vector<Blob> detectBlobs(const cv::Mat& image, Polarity polarity, const BlobOptions& options);
CircleGridDetection detectCircleGrid(const cv::Mat& image, const CircleGridTarget& target,
                                     const CircleGridDetectorOptions& options = {});
std::optional<EllipseFit> fitEllipse(const std::vector<Eigen::Vector2d>& points);

}  // namespace spancal::baseline
