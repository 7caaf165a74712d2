#pragma once
// Exact anti-aliased rendering of a PlanarScene through the full camera model.
//
// Each pixel integrates irradiance over its square [u-½, u+½]×[v-½, v+½] (box filter, linear
// in coverage, no gamma). A pixel whose footprint on the plane lies wholly inside one region
// (a disc, the bare plate, off the plate) takes that region's level; every other pixel — a
// disc rim, the plate edge, the horizon — is supersampled: S×S sub-pixel points, each mapped
// through the inverse distortion to a ray, intersected with the plane (behind the camera →
// background) and tested. Then, in order: a linear illumination gain, Gaussian blur (lens /
// defocus), scaling to full scale, Gaussian noise, rounding and clamping to 8 or 16 bits.
#include <opencv2/core.hpp>

#include <cstdint>

#include "calib/core/camera.hpp"
#include "calib/core/pose.hpp"
#include "calib/render/planar_scene.hpp"

namespace spancal {

struct RenderOptions {
  // S×S sub-samples in edge pixels (1..64). A pixel's coverage error is up to ~1/S for an
  // edge along the sample rows; over a rim that leaves centroid errors up to ~0.04 px at
  // S = 8 and < 0.003 px at S = 16 (measured, Ø15–Ø60 discs at f = 1600 px).
  int supersample = 16;
  double blur_sigma_px = 0;  // Gaussian blur after integration, px (0 = none)
  double noise_sigma = 0;    // Gaussian noise, grey levels at the output depth
  int bit_depth = 8;         // 8 (CV_8U) or 16 (CV_16U)
  uint64_t seed = 1;         // noise seed; the same seed gives the same image
  // Illumination gain 1 + gain_x·(u - W/2)/W + gain_y·(v - H/2)/H multiplies every level
  // (uneven light; 0, 0 = even). Must stay positive over the image.
  double gain_x = 0, gain_y = 0;
};

// Throws InputError for invalid options, a scene disc off the plane Z = 0, or bad intrinsics.
cv::Mat render(const CameraIntrinsics& cam, const Pose& T_cam_target, const PlanarScene& scene,
               const RenderOptions& options);

}  // namespace spancal
