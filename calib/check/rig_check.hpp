#pragma once
// Has the rig moved? A check of committed extrinsics against a short session (one to a few
// placements of the method-R target), beyond both papers.
//
// Two fits of the check's images, intrinsics held fixed (at the committed camera models:
// check_inputs.hpp):
//   free  — the check alone, solved as a calibration (closed form + joint adjustment,
//           rod_solver.hpp): T_base_cam of every camera it determines, with covariance Σ_check
//           (scaled by the check's own σ0², as every solution's).
//   fixed — the committed T_base_cam held fixed, only the rod pose of each placement fitted:
//           how well the committed calibration still predicts the images (RMS, px).
// Per camera:
//   change  δ = (dθ, dt) of the free estimate against the committed one (convention of
//           calib/core/extrinsics.hpp: R_check = exp([dθ]×) R_committed, t_check = t_committed
//           + dt, base coordinates), and its Mahalanobis distance
//           d² = δᵀ (Σ_check + Σ_committed)⁻¹ δ, χ²(6) for an unmoved camera, Σ_committed the
//           committed covariance given the intrinsics (the check holds them: their share of
//           the marginal covariance is not in the change; check_inputs.hpp);
//   fit     the free fit's residual scale² over the camera's share of the degrees of freedom,
//           divided by the camera's own residual scale² in the committed calibration
//           (calib/core/residual_scale.hpp): F(ν_check, ν_committed) for an unchanged camera,
//           since both scales are estimated — a camera whose images no longer fit its intrinsics
//           (refocused, lens touched, target damaged) fails it, moved or not.
// Each test's limit is the χ² (change) or F (fit) quantile for false_alarm_rate split evenly
// over every test made in the check (Bonferroni), so that an unmoved rig is reported moved or
// misfit with at most that rate.
// Changes are relative to the base camera: a moved base camera shows as every other camera
// moving the same way.
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "calib/core/extrinsics.hpp"
#include "calib/rod/rod_problem.hpp"
#include "calib/rod/rod_solver.hpp"

namespace spancal {

struct RigCheckOptions {
  // Nominal P(an unmoved rig is reported moved or misfit), per check. The tests' tails are
  // heavier than χ²/F on rendered sessions: 0.001 gives 0.16 % (1 placement) / 0.98 % (3) measured
  // (docs/check.md).
  double false_alarm_rate = 0.001;
  int min_points = 12;     // method R: circles a camera must show to be checked at all
  int min_bar_points = 6;  // method L: bar points a camera must show (10 per view on the paper's)
  CentreModel centre_model = CentreModel::AreaCentroid;
};

enum class CheckVerdict {
  Holds,       // within the limits
  Moved,       // change beyond the limit: recalibrate
  DoesNotFit,  // images do not fit the camera model: check focus / intrinsics, then recalibrate
  CannotTell,  // not seen, too few circles, or not linked to the base camera in the check
};
std::string checkVerdictName(CheckVerdict v);  // "holds", "moved", "does-not-fit", "cannot-tell"

struct CameraCheck {
  std::string camera;
  bool reference = false;  // the base camera: the others' changes are measured against it
  CheckVerdict verdict = CheckVerdict::CannotTell;
  std::string reason;  // why it cannot tell, or what stands out
  int views = 0, points = 0;

  double fixed_rms_px = 0;       // residual RMS with the committed extrinsics held fixed
  double free_rms_px = 0;        // residual RMS of the free fit
  double detector_sigma_px = 0;  // the detector's predicted centre σ (RMS over its points)
  // Fit test: the free fit's residual scale σ = √(SSR/ν) over this camera's dof share ν, against
  // its residual scale in the committed calibration; ratio (σ/σ_ref)², F(ν, ν_ref) if unchanged.
  bool fit_tested = false;
  double fit_sigma_px = 0, fit_dof = 0;
  double fit_reference_sigma_px = 0, fit_reference_dof = 0;
  std::string fit_reference;  // where the reference came from (file field, rebuilt, pooled)
  double fit_ratio = 0, fit_limit = 0;

  bool change_determined = false;
  // Directions of the change the check's placements determine: 6 for method R; method L's bar
  // seen once by a pair leaves the rotation about the bar (line_check.hpp), 5.
  int change_dof = 0;
  Eigen::Matrix<double, 6, 1> change = Eigen::Matrix<double, 6, 1>::Zero();  // dθ rad, dt mm
  Eigen::Matrix<double, 6, 6> change_covariance = Eigen::Matrix<double, 6, 6>::Zero();
  double rotation_arcsec = 0, translation_mm = 0;              // |dθ|, |dt|
  double sigma_rotation_arcsec = 0, sigma_translation_mm = 0;  // 1σ along dθ, along dt
  // d² = δᵀ W δ: W = (Σ_check + Σ_committed)⁻¹, over the directions the check determines
  // (method L: zero along the others). For any δ, e.g. the change against a moved file.
  Eigen::Matrix<double, 6, 6> change_weight = Eigen::Matrix<double, 6, 6>::Zero();
  double mahalanobis = 0;  // √d², "σ" in messages
  double mahalanobis_limit = 0;
  std::string message;  // one line for the operator
};

struct RigCheck {
  std::vector<CameraCheck> cameras;  // committed camera order
  CheckVerdict verdict = CheckVerdict::CannotTell;
  std::string summary;  // one line for the operator
  int placements = 0;
  int tests = 0;  // tests the false-alarm rate was split over
  // How the check was made, where the operator should know: intrinsics files that differ from
  // the committed models, a committed file without the covariance given the intrinsics.
  std::vector<std::string> notes;
};

// The part of a check that does not depend on the committed file: the usable views and the
// free fit. Fitted once, it can be judged against any committed calibration (the benchmark
// judges one check against many).
struct RodCheckFit {
  std::string base_camera;
  RodInput input;                // cameras and views the check can use (groups resolved)
  std::vector<double> sigma_px;  // detector σ per view of `input`
  std::map<std::string, int> points, views;     // every camera of the check
  std::map<std::string, std::string> unusable;  // camera -> why it cannot be judged
  int placements = 0;
  bool solved = false;  // false: fewer than 2 usable cameras linked to the base
  RodSolution free;
};

// Throws InputError for malformed input (σ count, non-finite σ, a view without a group).
RodCheckFit fitRodCheck(const RodInput& check, const std::vector<double>& view_sigma_px,
                        const std::string& base_camera, const RigCheckOptions& options = {});

// Judges a fit against the committed extrinsics (see checkRodRig for what throws).
RigCheck judgeRodCheck(const RodCheckFit& fit, const ExtrinsicsSolution& committed,
                       const RigCheckOptions& options = {});

// fitRodCheck + judgeRodCheck.
// `check`: the check session's cameras, target, rod and views (observations filled; cameras
// carry the committed camera models, checkIntrinsics() in check_inputs.hpp). `view_sigma_px`: the
// detector's predicted 1σ per centre coordinate for each view (parallel to check.views).
// `committed`: the extrinsics in use, with covariance. Throws InputError when the check names
// a camera the committed file does not have, or a different base camera; never throws for a
// camera it cannot judge (that camera's verdict says so).
RigCheck checkRodRig(const RodInput& check, const std::vector<double>& view_sigma_px,
                     const ExtrinsicsSolution& committed, const RigCheckOptions& options = {});

}  // namespace spancal
