#pragma once
// What the calibration report shows, as data: filled from a solved session
// (report_builder.hpp) and the quality gates (filled by whoever evaluates them: the daemon's
// gates are evaluated by the `spancal report` command; calib knows nothing of the daemon), then
// written as HTML with inline SVG plots (html_report.hpp). Units: px, mm, arcsec.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "calib/core/camera.hpp"
#include "calib/core/extrinsics.hpp"
#include "calib/guidance/guidance.hpp"

namespace spancal::report {

// One observed point and its residual (predicted − observed) in the final solution.
struct PointResidual {
  int placement = 0;
  int id = 0;
  Eigen::Vector2d observed_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d residual_px = Eigen::Vector2d::Zero();
};

struct CameraSection {
  std::string name;
  bool base = false;
  CameraIntrinsics intrinsics;
  CameraExtrinsics extrinsics;  // T_base_cam, 1σ, points, rms
  std::vector<PointResidual> residuals;
  double rms_px = 0, max_px = 0;  // over `residuals`
  int views_used = 0, views_refused = 0;
  guidance::CameraCoverage coverage;     // of the used views
  std::vector<unsigned char> image_png;  // a downscaled image of the first used view
  int image_placement = -1;              // which placement the image shows
};

struct ViewLine {
  std::string camera;
  bool used = false;
  std::string reason;  // why refused
  int points = 0;
  double rms_px = 0, max_px = 0;  // fitted residual
  double loo_rms_px = -1;         // leave-one-out prediction RMS of this view (-1: none)
};

struct PlacementSection {
  int placement = 0;
  std::vector<ViewLine> views;
  bool used = false;                              // at least one view entered the fit
  bool loo_checked = false;                       // leave-one-out ran for it
  std::string loo_skipped;                        // why not
  double loo_rms_px = 0;                          // prediction RMS of the left-out placement
  double loo_shift_arcsec = 0, loo_shift_mm = 0;  // largest move of any camera without it
  // The operator guidance replayed on it (calib/guidance: against the placements before it).
  std::string guidance = "good";
};

// One quality gate, evaluated: value against limit.
struct GateResult {
  std::string gate;     // e.g. "max_rms_px"
  std::string subject;  // "fit" or a camera name
  double value = 0, limit = 0;
  bool upper = true;  // pass when value <= limit (else value >= limit)
  bool pass = true;
  std::string unit;  // " px", " mm", "\"" …
};

// A check table (method R's reverse calculation, method L's distance check): columns and rows
// of text, plus one headline figure.
struct CheckTable {
  std::string title;
  std::string explanation;
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  std::string headline;     // e.g. "rms 0.012 mm over 98 points"
  std::string unavailable;  // non-empty: the check could not run, and why
};

struct CameraMove {
  std::string camera;
  bool in_previous = true;
  double rotation_arcsec = 0, translation_mm = 0;  // previous T_base_cam vs this one
  Eigen::Vector3d translation_delta_mm = Eigen::Vector3d::Zero();  // base frame
  double sigma_rotation_arcsec = 0, sigma_translation_mm = 0;      // current 1σ (cameraSigma)
};
struct PreviousDiff {
  std::string source;  // file it came from
  int revision = 0;
  std::string created;
  std::vector<CameraMove> cameras;
};

// A target placement drawn in the rig views: outline polygons in the base frame.
struct TargetOutline {
  int placement = 0;
  std::vector<Eigen::Vector3d> points_base;  // closed polygon (plate) or segment (bar)
  bool closed = true;
};

struct CalibrationReport {
  std::string session_id, session_dir, created;
  char method = 'R';            // 'R' or 'L'
  std::string solution_method;  // "R-joint", "L-bundle"
  std::string base_camera;
  ExtrinsicsSolution solution;
  std::optional<int> committed_revision;  // from an extrinsics file in the session dir
  std::string committed_source;
  std::vector<CameraSection> cameras;
  std::vector<PlacementSection> placements;
  int placements_used = 0, placements_rejected = 0;
  int views_used = 0, views_refused = 0;
  double fit_rms_px = 0;  // over every residual
  // Leave-one-placement-out: overall prediction RMS and largest shifts; run = false when not.
  bool loo_run = false;
  double loo_rms_px = 0, loo_fitted_rms_px = 0, loo_max_shift_arcsec = 0, loo_max_shift_mm = 0;
  std::vector<GateResult> gates;  // empty: not evaluated
  std::string gates_source;       // where the limits came from
  CheckTable method_check;
  std::optional<PreviousDiff> previous;
  std::vector<TargetOutline> targets;
  std::vector<std::string> notes;  // anything the reader should know (e.g. what was skipped)

  bool gatesPass() const {
    for (const auto& g : gates)
      if (!g.pass) return false;
    return true;
  }
  const CameraSection* camera(const std::string& name) const {
    for (const auto& c : cameras)
      if (c.name == name) return &c;
    return nullptr;
  }
};

}  // namespace spancal::report
