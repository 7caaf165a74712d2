#include "calib/pipeline/calibration_method.hpp"

#include <algorithm>
#include <initializer_list>
#include <iterator>
#include <stdexcept>

#include "calib/core/error.hpp"
#include "calib/detect/circle_grid_detector.hpp"
#include "calib/geometry/planar_pose.hpp"
#include "calib/line/line_detector.hpp"
#include "calib/pipeline/line_pipeline.hpp"
#include "calib/pipeline/result_records.hpp"
#include "calib/pipeline/rod_pipeline.hpp"

namespace spancal {

namespace {

// The image must be the size the intrinsics were calibrated for; a mismatch is named.
std::optional<std::string> sizeMismatch(const CameraIntrinsics& in, const cv::Mat& image) {
  if (image.cols == in.width && image.rows == in.height) return std::nullopt;
  return "image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
         ", the intrinsics are for " + std::to_string(in.width) + "x" + std::to_string(in.height);
}

// The solve's stages in order, the last being the final solution: each camera's fit and how
// far the final T_base_cam is from the stage's (generic, for every reader of the record).
std::vector<RecordStage> stagesOf(
    std::initializer_list<std::pair<const char*, const ExtrinsicsSolution*>> stages) {
  const ExtrinsicsSolution& last = *std::prev(stages.end())->second;
  std::vector<RecordStage> out;
  for (const auto& [name, sol] : stages) {
    RecordStage st{name, {}};
    for (const auto& c : sol->cameras) {
      RecordStage::Camera sc{c.camera, c.rms_px, 0, 0};
      for (const auto& f : last.cameras)
        if (f.camera == c.camera) {
          const PoseDifference d = poseDifference(c.T_base_cam, f.T_base_cam);
          sc.rotation_change_arcsec = d.rotation_arcsec;
          sc.translation_change_mm = d.translation_mm;
        }
      st.cameras.push_back(sc);
    }
    out.push_back(std::move(st));
  }
  return out;
}

// Method R's detector: the circle grid, built once.
class GridViewDetector final : public ViewDetector {
 public:
  explicit GridViewDetector(const CircleGridTargetConfig& grid) : target_(grid) {}

  ViewDetection detect(const std::string& /*camera*/, const CameraIntrinsics& intrinsics,
                       const cv::Mat& image) const override {
    ViewDetection v;
    if (const auto why = sizeMismatch(intrinsics, image)) {
      v.reason = *why;
      return v;
    }
    CircleGridDetectorOptions opt;
    opt.camera = intrinsics;
    try {
      const CircleGridDetection d = detectCircleGrid(image, target_, opt);
      v.found = d.found();
      for (const auto& c : d.circles)
        v.circles.push_back({c.id, c.centre_px, c.centre_sigma_px, c.area_px});
      // The detector's reason names the target already ("target absent: …").
      if (!v.found) v.reason = d.reason.empty() ? "target not found" : d.reason;
      if (v.found && d.circles.size() >= 4) {
        std::vector<Eigen::Vector2d> plane, image_px;
        for (const auto& c : d.circles) {
          plane.push_back(target_.circle(c.id).centre_target.head<2>());
          image_px.push_back(c.centre_px);
        }
        try {
          v.T_cam_target = planarPoseInitial(intrinsics, plane, image_px);
        } catch (const SolveError&) {
          // A degenerate homography: no attitude for the guidance (the solve refines every
          // pose itself and reports such a view).
        }
      }
    } catch (const InputError& e) {
      v.reason = e.what();
    }
    return v;
  }

 private:
  CircleGridTarget target_;
};

// Method L's detector: the bar, built once.
class BarViewDetector final : public ViewDetector {
 public:
  explicit BarViewDetector(const BarTargetConfig& bar) : target_(bar) {}

  ViewDetection detect(const std::string& camera, const CameraIntrinsics& intrinsics,
                       const cv::Mat& image) const override {
    ViewDetection v;
    if (const auto why = sizeMismatch(intrinsics, image)) {
      v.reason = *why;
      return v;
    }
    try {
      LineDetection d = detectBar(image, target_, intrinsics, camera, -1);
      v.found = true;
      v.circles = std::move(d.view.circles);
    } catch (const std::exception& e) {  // SolveError: no consistent bar; InputError: bad image
      v.reason = std::string("bar not found: ") + e.what();
    }
    return v;
  }

 private:
  BarTarget target_;
};

// Method R (docs/design.md): the circle-grid plate moved along the rod, calib/pipeline/
// rod_pipeline.hpp.
class RodMethod final : public CalibrationMethod {
 public:
  Method method() const override { return Method::R; }
  std::string targetName() const override { return "the target"; }
  std::unique_ptr<ViewDetector> detector(const TargetSpec& spec) const override {
    return std::make_unique<GridViewDetector>(spec.grid);
  }
  int defaultMinPointsPerView() const override { return 20; }

  CalibrationResult calibrate(const Session& s, const CalibrationOptions& o) const override {
    RodPipelineOptions po;
    po.leave_one_out = o.leave_one_out;
    if (o.projected_centre_model) po.solver.centre_model = CentreModel::ProjectedCentre;
    const RodPipelineResult r = solveRodSession(s, po);
    CalibrationResult out{rodResultRecord(s, r, o.leave_one_out, po.solver.centre_model)};
    out.record.stages = stagesOf(
        {{"closed form", &r.closed_form.extrinsics}, {"joint adjustment", &r.joint.extrinsics}});
    return out;
  }

  SessionCheck check(const Session& s, const ExtrinsicsSolution& committed,
                     const RigCheckOptions& options) const override {
    return checkRodSession(s, committed, options);
  }

  std::unique_ptr<RigSimulation> simulateRig(const std::filesystem::path& dir,
                                             const RigSimOptions& options) const override {
    return simulateRodRigSession(dir, options);
  }
};

// Method L (docs/design.md): the bar placed freely, calib/pipeline/line_pipeline.hpp.
class LineMethod final : public CalibrationMethod {
 public:
  Method method() const override { return Method::L; }
  std::string targetName() const override { return "the bar"; }

  std::unique_ptr<ViewDetector> detector(const TargetSpec& spec) const override {
    return std::make_unique<BarViewDetector>(spec.bar);
  }
  // A camera sees only its range of the bar's points (the paper: 10 of 21): a view counts from
  // 6 (the detector needs 3; the rest check the 1-D projective map through them).
  int defaultMinPointsPerView() const override { return 6; }

  CalibrationResult calibrate(const Session& s, const CalibrationOptions& o) const override {
    LinePipelineOptions po;
    po.leave_one_out = o.leave_one_out;
    const LinePipelineResult r = solveLineSession(s, po);
    CalibrationResult out{lineResultRecord(s, r, o.leave_one_out)};
    out.record.stages = stagesOf(
        {{"linear solution", &r.report.linear}, {"bundle adjustment", &r.report.adjusted}});
    return out;
  }

  SessionCheck check(const Session& s, const ExtrinsicsSolution& committed,
                     const RigCheckOptions& options) const override {
    return checkLineSession(s, committed, options);
  }

  std::unique_ptr<RigSimulation> simulateRig(const std::filesystem::path& dir,
                                             const RigSimOptions& options) const override {
    return simulateLineRigSession(dir, options);
  }
};

}  // namespace

const CalibrationMethod& calibrationMethod(Method m) {
  static const RodMethod rod;
  static const LineMethod line;
  for (const CalibrationMethod* c : std::initializer_list<const CalibrationMethod*>{&rod, &line})
    if (c->method() == m) return *c;
  throw std::logic_error("calibration method " + std::to_string(static_cast<int>(m)) +
                         " is not in the registry");
}

}  // namespace spancal
