#include "calib/controller/calibration_method.hpp"

#include <algorithm>
#include <initializer_list>
#include <iterator>
#include <stdexcept>

#include "calib/core/error.hpp"
#include "calib/pipeline/line_pipeline.hpp"
#include "calib/pipeline/result_records.hpp"
#include "calib/pipeline/rod_pipeline.hpp"

namespace spancal {

namespace {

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

// Method R (docs/design.md): the circle-grid plate moved along the rod, calib/pipeline/
// rod_pipeline.hpp.
class RodMethod final : public CalibrationMethod {
 public:
  Method method() const override { return Method::R; }
  std::string targetName() const override { return "the target"; }
  std::unique_ptr<ViewDetector> detector(const TargetSpec& spec) const override {
    return makeGridViewDetector(spec.grid);
  }
  int defaultMinPointsPerView() const override { return 20; }

  CalibrationResult calibrate(const Session& s, const SessionDetections& detections,
                              const CalibrationOptions& o) const override {
    RodPipelineOptions po;
    po.leave_one_out = o.leave_one_out;
    po.solver.threads = o.threads;
    if (o.projected_centre_model) po.solver.centre_model = CentreModel::ProjectedCentre;
    const RodPipelineResult r = solveRodSession(s, detections, po);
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
    return makeBarViewDetector(spec.bar);
  }
  // A camera sees only its range of the bar's points (the paper: 10 of 21): a view counts from
  // 6 (the detector needs 3; the rest check the 1-D projective map through them).
  int defaultMinPointsPerView() const override { return 6; }

  CalibrationResult calibrate(const Session& s, const SessionDetections& detections,
                              const CalibrationOptions& o) const override {
    LinePipelineOptions po;
    po.leave_one_out = o.leave_one_out;
    po.threads = o.threads;
    const LinePipelineResult r = solveLineSession(s, detections, po);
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

CalibrationResult calibrateSession(const Session& s, const CalibrationOptions& o) {
  const CalibrationMethod& m = calibrationMethod(s.method);
  const auto detector = m.detector({s.grid, s.bar});
  return m.calibrate(s, detectSession(s, *detector, sessionCameraModels(s), o.threads), o);
}

}  // namespace spancal
