#pragma once
// Bundle adjustment of method L (Liu, Zhang, Wei 2008, sections 2.4-2.5, eqs. 7-9), extended
// to any number of cameras: unknowns are T_base_cam of every non-base camera and, per
// placement, the bar's first point P_f and its two angles (alpha, beta) of eq. (7); the cost
// is the pixel reprojection error of the VISIBLE points only (eq. 9), through the full camera
// model (distortion included), optionally under a Huber loss. A placement may be seen by any
// subset of two or more cameras. With two cameras this is exactly the paper's eq. (9).
//
// Measurement model: by default the area centroid a blob detector measures
// (disc_centroid_model, calib/geometry/disc_projection.hpp, each circle at its own diameter:
// the markers at marker_diameter_mm). It is not the image of the circle's centre (the paper's
// model): on the paper's rig camera 2, turned 35° from camera 1, sees the bar obliquely along
// its length, and the perspective bias moves its image of the bar along the bar against camera
// 1's (~0.012 px each way, about twice that for the 9 mm markers at the ends). The bar's pose
// absorbs a common shift, not that difference, so the projected-centre model turns camera 2
// about the vertical: on rendered images ~2x the bound at the detector's noise and a
// consistent sign (bench/line/study_line_rendered, docs/accuracy.md). The area centroid needs
// the display plane; it contains the bar, so one more unknown per placement, its roll about
// the bar (BarPlacement::planeNormal(); started at `roll` of the initial placement, 0 = facing
// the base camera). The roll moves the bias mostly across the bar, where the bar's pose absorbs
// it, so it hardly touches the extrinsics, but left at a wrong value (a display turned 30°
// from facing the cameras) it leaves a misfit that inflates sigma0 by ~20 %; on rendered images
// the data find it (sigma0 then equals the detector's noise). So no prior by default. A prior
// (roll_prior_rad > 0) is a residual (roll - start) / roll_prior_rad next to pixel residuals of
// a few thousandths of a px: it holds the roll far tighter than its value says. solveLine
// runs the point model first and starts the disc model from it, each display facing the
// cameras that saw it.
//
// Covariance: (J^T J)^-1 of the extrinsics (placements marginalised) scaled by
// sigma0^2 = SSR / dof, in the convention of calib/core/extrinsics.hpp (calib/optim).
//
// Inputs with their uncertainty (issue 12; LineUncertainty): as method R's joint adjustment
// (rod_solver.hpp), the intrinsics of every camera with a covariance (components with σ = 0
// held) and the bar's spacing scale are freed with a Gaussian prior each
// (calib/optim/prior_costs.hpp); the image residuals are weighted by 1/σ_d², σ_d the fit's
// own residual scale (passes until it changes by < 2 %), so the covariance H^-1 is marginal
// over every refined input, and a held input with a 1σ enters it as a consider term. The
// error budget splits it into detection noise, intrinsics and bar spacing. The bar spacing is
// a uniform scale of the scene (the cameras use disjoint points of the bar): the images
// hardly inform it and its 1σ goes into the translation through the prior.
#include <array>
#include <map>
#include <string>
#include <vector>

#include "calib/core/extrinsics.hpp"
#include "calib/line/line_types.hpp"
#include "calib/optim/joint_covariance.hpp"

namespace spancal {

// How the area-centroid model is differentiated (issue 23): the rim's derivatives in closed form
// (disc_centroid_jacobian.hpp, 8 rim samples), or the pre-issue-23 path — Ceres' Jets through
// discImageCentroid's 16 rim samples, ~4x the cost per iteration, run to the full tolerances —
// kept so a benchmark can run both on the same data (bench/line/bench_line). Their residuals
// agree to ≤ 2e-11 px, their solutions to < 1e-3″ / 1e-5 mm (the closed-form path stops when
// the extrinsics have settled, line_bundle.cpp).
enum class DiscJacobian { Analytic, Jets };

struct LineBundleOptions {
  double huber_px = 0;  // > 0: Huber loss with this scale (px); 0: plain least squares
  int max_iterations = 100;
  bool covariance = true;
  bool fix_cameras = false;         // hold T_base_cam at the initial values (fit placements only)
  bool disc_centroid_model = true;  // predict area centroids (adds a roll per placement);
                                    // false: the paper's projected circle centres
  double roll_prior_rad = 0;        // > 0: prior on each roll about its start, rad per px (0: none)
  DiscJacobian disc_jacobian = DiscJacobian::Analytic;
  // Inputs with a stated 1σ are refined unless held here; held, their 1σ still enters the
  // covariance.
  bool refine_intrinsics = true;
  bool refine_spacing = true;
};

// The inputs after the adjustment, and how far each moved in units of its prior σ
// ((refined − given) / σ; 0 where exact or held).
struct LineRefinedInputs {
  std::map<std::string, CameraIntrinsics> intrinsics;                    // every camera
  std::map<std::string, std::array<double, 10>> intrinsics_shift_sigma;  // camera.hpp order
  std::map<std::string, IntrinsicsCovariance> intrinsics_covariance;     // after the adjustment
  std::map<std::string, bool> intrinsics_refined;
  double spacing_scale = 1, spacing_shift_sigma = 0;
  double residual_sigma_px = 0;  // σ_d the image residuals were weighted with (0: unweighted)
  int passes = 0;
};

struct LineBundleResult {
  std::map<std::string, Pose> T_base_cam;  // every camera, the base at identity
  std::map<std::string, Eigen::Matrix<double, 6, 6>> covariance;  // non-base, scaled by sigma0^2
  // The same given the intrinsics (calib/core/extrinsics.hpp's covariance_given_intrinsics).
  std::map<std::string, Eigen::Matrix<double, 6, 6>> covariance_given_intrinsics;
  std::vector<BarPlacement> placements;
  std::vector<ViewResidual> views;
  int observations = 0;  // scalar residuals / 2
  int parameters = 0;
  int dof = 0;
  double sigma0_px = 0;
  int iterations = 0;
  bool converged = false;
  LineRefinedInputs refined;
  std::vector<ErrorBudget> budget;  // per non-base camera (with covariance)
  // With covariance: every non-base camera's T_base_cam, the refined intrinsics and bar scale,
  // with their cross blocks (joint_covariance.hpp; the placements marginalised); its diagonal
  // blocks are `covariance` and refined.intrinsics_covariance.
  JointCovariance joint_covariance;
};

// cameras[0..]: the cameras (with intrinsics) that appear in `views`; `base`: the base camera's
// name (held at identity). initial_T_base_cam: every non-base camera; initial_placements: every
// placement that has views of two or more cameras (others are ignored). Throws SolveError
// when a camera has no observation, or the problem does not determine the extrinsics.
LineBundleResult adjustLine(const BarTarget& target, const std::vector<NamedCamera>& cameras,
                            const std::string& base, const std::vector<TargetView>& views,
                            const std::map<std::string, Pose>& initial_T_base_cam,
                            const std::vector<BarPlacement>& initial_placements,
                            const LineBundleOptions& options = {},
                            const LineUncertainty& uncertainty = {});

// Residuals (px) of one view under given extrinsics and placement: predicted - observed, the
// prediction by the given measurement model (the area centroid uses placement.roll; its
// closed-form evaluation, 8 rim samples).
std::vector<Eigen::Vector2d> lineViewResiduals(
    const BarTarget& target, const CameraIntrinsics& cam, const Pose& T_base_cam,
    const BarPlacement& placement, const TargetView& view,
    bool disc_centroid_model = LineBundleOptions{}.disc_centroid_model);

// Cramer-Rao bound of the extrinsics for the given design (views' ids and cameras, not their
// measured values) at the true parameters and Gaussian noise sigma_px per coordinate: the
// covariance (J^T J)^-1 sigma^2 in the convention of extrinsics.hpp, per non-base camera.
// With a stated input uncertainty it is the bound of the joint problem with those priors
// (intrinsics and spacing at the cameras' values, refined or held as `options` says).
std::map<std::string, Eigen::Matrix<double, 6, 6>> lineCramerRao(
    const BarTarget& target, const std::vector<NamedCamera>& cameras, const std::string& base,
    const std::vector<TargetView>& views, const std::map<std::string, Pose>& T_base_cam,
    const std::vector<BarPlacement>& placements, double sigma_px, bool disc_centroid_model = true,
    const LineUncertainty& uncertainty = {}, const LineBundleOptions& options = {});

}  // namespace spancal
