#pragma once
// Method R's circle-grid detector (Wu et al. 2018, section 3): finds the N×M solid circles of
// a CircleGridTarget in one image and names each by its target id, or refuses with a reason.
//
// Identification as in the paper: blob areas order the grid — the smallest circle is the
// origin, the two largest are the markers, and the large circle nearer the origin lies on the
// target X axis. Because perspective changes areas across the image by more than the
// 4× steps between the kinds, sizes are compared LOCALLY (a blob against the median of its
// nearest neighbours): a small-circle candidate is ≤ ½ its neighbours, a marker candidate ≥ 2×.
// Every (origin, X-marker, corner-marker) triple gives an affine map of the grid; it is grown
// into a homography by matching predicted grid points to blobs of the expected size, refitting,
// and matching again. The hypothesis with the most circles wins; if another assignment of the
// markers explains nearly as many, the orientation is ambiguous and the image is refused.
//
// Missing circles are left out, never guessed: a circle is reported only when a blob of the
// right size and shape lies where the grid predicts it (occluded, cut by the image border,
// merged with clutter → dropped).
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

#include "calib/core/camera.hpp"
#include "calib/detect/blob.hpp"
#include "calib/target/circle_grid_target.hpp"

namespace spancal {

struct CircleGridDetectorOptions {
  BlobOptions blob;
  // With intrinsics, blob centres are undistorted before the grid is fitted, which tightens
  // the gates; without, the homography absorbs the distortion (looser residual limit).
  std::optional<CameraIntrinsics> camera;
  int min_circles = 12;  // fewer found circles → refusal
  double match_gate_pitch =
      0.3;                      // a blob must lie within this fraction of a pitch of its prediction
  double area_tolerance = 1.5;  // measured / predicted area within [1/x, x]
  double max_ellipse_residual_px = 0.35;  // edge points vs fitted ellipse (occlusion, merging)
  double min_edge_coverage = 0.9;         // fraction of rays that found the rim
  double ambiguity_ratio = 0.85;  // a rival orientation with ≥ this × the best count → refuse
};

enum class GridRefusal { None, TargetAbsent, OrientationAmbiguous, TooFewCircles };

struct DetectedCircle {
  int id = 0;                                           // target id (conventions.md)
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();  // area centroid, distorted pixels
  double area_px = 0;
  double centre_sigma_px = 0;   // predicted 1σ per coordinate from the image noise
  double grid_residual_px = 0;  // distance to the fitted grid homography (perspective bias
                                // and distortion included: a consistency figure, not an error)
  Blob blob;
};

struct DetectionTimings {
  double segment_ms = 0;   // half-resolution threshold + connected components
  double measure_ms = 0;   // sub-pixel centre of every blob
  double identify_ms = 0;  // markers, hypotheses, grid growing
  double total_ms = 0;
};

struct CircleGridDetection {
  GridRefusal refusal = GridRefusal::None;
  std::string reason;                   // why it was refused (empty when found)
  std::vector<DetectedCircle> circles;  // ordered by id
  Eigen::Matrix3d H_image_target = Eigen::Matrix3d::Identity();  // target mm → (undistorted) px
  int blobs_found = 0;  // all blobs the segmentation measured (diagnostics)
  DetectionTimings timings;
  bool found() const { return refusal == GridRefusal::None; }
};

// Throws InputError for an image that is not 8/16-bit single-channel; every other failure is a
// refusal in the result.
CircleGridDetection detectCircleGrid(const cv::Mat& image, const CircleGridTarget& target,
                                     const CircleGridDetectorOptions& options = {});

}  // namespace spancal
