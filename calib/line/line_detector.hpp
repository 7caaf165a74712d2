#pragma once
// Method L's detector: the bar's collinear circles in a cluttered image.
//
// 1. Blobs with sub-pixel area-centroid centres (calib/detect, detectBlobs).
// 2. Centres undistorted to ideal pixels (fx * normalised), where the bar's image is straight.
// 3. RANSAC line through pairs of blobs; inliers within line_tolerance_px, then the total
//    least-squares line of the inliers.
// 4. Order along the line; split the run where a gap is not within [1/max_gap_ratio,
//    max_gap_ratio] x its neighbour's (clutter on the line, a missing circle) and keep the
//    longest run.
// 5. Markers: blobs whose area differs from the run's median towards the marker diameter.
// 6. Indexing: every (direction, offset) that puts the run on the bar, matches the marker
//    pattern and (when the camera has a configured range) places >= 3 points in that range;
//    exactly one must survive, else the image is refused with the reason.
// 7. Consistency: the 1-D projective map through the indexed points (line_map.hpp) must
//    predict every point within max_map_residual_px.
// Only the points in the camera's configured range are returned (all, without a range).
#include <opencv2/core.hpp>

#include <cstdint>
#include <string>

#include "calib/core/camera.hpp"
#include "calib/detect/blob.hpp"
#include "calib/line/line_types.hpp"

namespace spancal {

struct LineDetectorOptions {
  BlobOptions blobs;
  double line_tolerance_px = 1.5;    // blob centre to line (ideal pixels)
  double max_gap_ratio = 1.35;       // neighbouring gaps along the line
  double max_area_ratio = 3.0;       // a line blob's area vs the run's median (non-markers)
  double max_map_residual_px = 0.5;  // 1-D projective consistency after indexing
  int ransac_iterations = 400;
  std::uint64_t seed = 1;
};

struct LineDetection {
  TargetView view;        // the points of the camera's range, ids assigned
  int blobs = 0;          // blobs found in the image
  int line_blobs = 0;     // blobs in the chosen run
  bool reversed = false;  // ids decrease along the image line's direction of travel
  double map_rms_px = 0;  // residual of the 1-D projective map through the returned points
};

// Throws SolveError with the reason when the image holds no bar with a consistent indexing
// (too few collinear circles, ambiguous or contradictory markers, fewer than 3 points in the
// camera's range) and InputError for an unusable image. `placement` (0-based) is the view's
// placement, named 1-based in messages; -1 when the caller does not know it.
LineDetection detectBar(const cv::Mat& image, const BarTarget& target,
                        const CameraIntrinsics& intrinsics, const std::string& camera,
                        int placement, const LineDetectorOptions& options = {});

}  // namespace spancal
