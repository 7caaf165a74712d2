#include <cstdio>
#include <iostream>

#include "calib/core/error.hpp"
#include "calib/io/atomic_file.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "calib/io/intrinsics_file.hpp"
#include "calib/pipeline/calibration_method.hpp"
#include "daemon/cli/commands.hpp"
#include "daemon/cli/progress.hpp"

namespace spancal::cli {

namespace {

struct SolveArgs {
  std::string dir;
  double max_rms_px = 1.0;
  bool no_leave_one_out = false;
  bool centre_model = false;
};

void printDetections(const std::vector<ViewDetectionReport>& detections) {
  std::printf("detections:\n");
  for (const auto& d : detections) {
    if (d.found && d.centre_sigma_px > 0)
      std::printf("  placement %3d  %-8s %2d circles  (centre 1σ %.3f px)\n", d.placement + 1,
                  d.camera.c_str(), d.circles, d.centre_sigma_px);
    else if (d.found)  // method L's bar detector predicts no per-point 1σ: none is claimed
      std::printf("  placement %3d  %-8s %2d points\n", d.placement + 1, d.camera.c_str(),
                  d.circles);
    else
      std::printf("  placement %3d  %-8s REFUSED: %s\n", d.placement + 1, d.camera.c_str(),
                  d.reason.c_str());
  }
}

void printCameras(const ExtrinsicsSolution& sol, const ExtrinsicsSolution& initial) {
  std::printf("  %-8s %28s %22s %22s %8s %10s\n", "camera", "translation mm", "1σ mm", "1σ arcsec",
              "rms px", "vs initial");
  for (size_t k = 0; k < sol.cameras.size(); ++k) {
    const auto& c = sol.cameras[k];
    const auto& cf = initial.cameras[k];
    const Eigen::Vector3d t = c.T_base_cam.translation();
    const PoseDifference moved = poseDifference(cf.T_base_cam, c.T_base_cam);
    std::printf(
        "  %-8s (%9.3f %8.3f %8.3f) (%6.3f %6.3f %6.3f) (%6.2f %6.2f %6.2f) %8.4f %7.3f mm\n",
        c.camera.c_str(), t.x(), t.y(), t.z(), c.sigma_translation_mm.x(),
        c.sigma_translation_mm.y(), c.sigma_translation_mm.z(), c.sigma_rotation_arcsec.x(),
        c.sigma_rotation_arcsec.y(), c.sigma_rotation_arcsec.z(), c.rms_px, moved.translation_mm);
  }
  std::printf("  sigma0 %.4f px, dof %d\n", sol.sigma0_px, sol.dof);
}

constexpr const char* kIntrinsicNames[10] = {"fx", "fy", "cx", "cy", "skew",
                                             "k1", "k2", "p1", "p2", "k3"};

void printShifts(const std::string& camera, const std::array<double, 10>& shift_sigma) {
  std::printf("  %-8s", camera.c_str());
  for (size_t i = 0; i < 10; ++i)
    if (shift_sigma[i] != 0) std::printf(" %s %+.2fσ", kIntrinsicNames[i], shift_sigma[i]);
  std::printf("\n");
}

// One table for both methods: the 1σ of every non-base camera by source (method L has no rod:
// its part is 0; its target part is the bar's scale).
void printBudget(const std::vector<ErrorBudget>& budget) {
  if (budget.empty()) return;
  std::printf("\nerror budget (1σ, mm / arcsec): noise, intrinsics, rod, target = total\n");
  for (const auto& b : budget)
    std::printf("  %-8s %.4f/%.2f  %.4f/%.2f  %.4f/%.2f  %.4f/%.2f = %.4f/%.2f\n", b.camera.c_str(),
                b.noise_mm, b.noise_arcsec, b.intrinsics_mm, b.intrinsics_arcsec, b.rod_mm,
                b.rod_arcsec, b.target_mm, b.target_arcsec, b.total_mm, b.total_arcsec);
}

void printSummary(const LinePipelineResult& r) {
  printDetections(r.detections);
  std::printf(
      "\nextrinsics T_base_cam (base %s), bundle adjustment over %zu views (vs the linear "
      "solution):\n",
      r.report.adjusted.base_camera.c_str(), r.input.views.size());
  printCameras(r.report.adjusted, r.report.linear);
  if (!r.leave_one_out.placements.empty())
    std::printf(
        "\nleave-one-placement-out: prediction rms %.4f px (fitted %.4f px) over %zu "
        "placements\n",
        r.leave_one_out.predicted_rms_px, r.leave_one_out.fitted_rms_px,
        r.leave_one_out.placements.size());
  for (const auto& sk : r.leave_one_out.skipped)
    std::printf("  placement %d not checked: %s\n", sk.placement + 1, sk.reason.c_str());
  const LineRefinedInputs& ref = r.report.refined;
  if (r.input.uncertainty.any()) {
    std::printf(
        "\nrefined inputs (shift in units of their prior 1σ; %d passes, image residuals "
        "weighted with σ %.4f px):\n",
        ref.passes, ref.residual_sigma_px);
    for (const auto& c : r.input.cameras) {
      const auto it = ref.intrinsics_shift_sigma.find(c.name);
      if (it != ref.intrinsics_shift_sigma.end()) printShifts(c.name, it->second);
    }
    std::printf("  bar scale %.7f (%+.2fσ)\n", ref.spacing_scale, ref.spacing_shift_sigma);
  }
  printBudget(r.report.budget);
  std::printf("\nmodel-fit gate: %s\n", r.gate.pass ? "pass" : "REFUSED");
  for (const auto& c : r.gate.cameras)
    std::printf("  %-8s sigma0 %.4f px (%.2f× predicted), imaged size %+.3f %%\n", c.camera.c_str(),
                c.sigma0_px, c.chi2_ratio, 100 * c.size_error);
}

void printSummary(const RodPipelineResult& r) {
  printDetections(r.detections);
  std::printf(
      "\nextrinsics T_base_cam (base %s), joint adjustment over %zu views (vs the "
      "closed form):\n",
      r.joint.extrinsics.base_camera.c_str(), r.input.views.size());
  printCameras(r.joint.extrinsics, r.closed_form.extrinsics);
  std::printf("  closed form rms:");
  for (const auto& c : r.closed_form.extrinsics.cameras)
    std::printf(" %s %.4f px", c.camera.c_str(), c.rms_px);
  std::printf("\n");
  if (!r.reverse.empty()) {
    std::printf(
        "\nreverse calculation (paper sec. 4.3; distance of corresponding points vs rod "
        "offset):\n");
    for (const auto& p : r.reverse)
      std::printf(
          "  placement %3d  %s-%s  %2d points  expected %.1f mm  mean %+.4f  rms %.4f  max %.4f "
          "mm\n",
          p.placement + 1, p.camera_a.c_str(), p.camera_b.c_str(), p.points, p.expected_mm,
          p.mean_deviation_mm, p.rms_deviation_mm, p.max_abs_deviation_mm);
  }
  const RodRefinedInputs& ref = r.joint.refined;
  if (r.input.uncertainty.any()) {
    std::printf(
        "\nrefined inputs (shift in units of their prior 1σ; %d passes, image residuals "
        "weighted with σ %.4f px):\n",
        ref.passes, ref.residual_sigma_px);
    for (size_t k = 0; k < r.input.cameras.size(); ++k)
      printShifts(r.input.cameras[k].name, ref.intrinsics_shift_sigma[k]);
    for (size_t g = 1; g < ref.group_offsets_mm.size(); ++g)
      std::printf("  rod group %zu offset %.4f mm (%+.2fσ)\n", g, ref.group_offsets_mm[g],
                  ref.offset_shift_sigma[g]);
    std::printf("  plate scale %.7f (%+.2fσ)\n", ref.plate_scale, ref.plate_scale_shift_sigma);
  }
  printBudget(r.joint.budget);
  std::printf("\nmodel-fit gate: %s (sigma0 %.4f px, detector predicts %.4f px)\n",
              r.gate.pass ? "pass" : "REFUSED", r.gate.sigma0_px, r.gate.predicted_sigma_px);
  for (const auto& c : r.gate.cameras)
    std::printf("  %-8s sigma0 %.4f px (%.2f× predicted), imaged size %+.3f %%\n", c.camera.c_str(),
                c.sigma0_px, c.chi2_ratio, 100 * c.size_error);
  if (!r.leave_one_out.placements.empty()) {
    const auto& l = r.leave_one_out;
    std::printf(
        "\nleave-one-placement-out: prediction rms %.4f px over %d points; extrinsics move "
        "up to %.2f arcsec / %.4f mm\n",
        l.prediction_rms_px, l.predicted_points, l.max_shift_arcsec, l.max_shift_mm);
    for (const auto& p : l.placements)
      if (!p.skipped.empty())
        std::printf("  placement %d not checked: %s\n", p.placement + 1, p.skipped.c_str());
  }
}

}  // namespace

Runner addSolveCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "solve", "Detect, solve and write DIR/extrinsics.{yaml,json} and DIR/solution.json");
  auto args = std::make_shared<SolveArgs>();
  cmd->add_option("DIR", args->dir, "Session directory (docs/session-format.md)")->required();
  cmd->add_option("--max-rms-px", args->max_rms_px,
                  "Refuse (write nothing) when a camera's reprojection RMS exceeds this");
  cmd->add_flag("--no-leave-one-out", args->no_leave_one_out, "Skip the leave-one-out check");
  cmd->add_flag("--centre-model", args->centre_model,
                "Model centres as projected circle centres (the papers' biased model)");
  return [args]() {
    const Session s = loadSession(args->dir);
    CalibrationOptions o;
    o.leave_one_out = !args->no_leave_one_out;
    o.projected_centre_model = args->centre_model;
    const CalibrationResult r = [&] {
      Progress p("solve: detecting and solving " + std::to_string(s.placements.size()) +
                 " placements (method " + methodName(s.method) + ")");
      return calibrateSession(s, o);
    }();
    std::visit([](const auto& detail) { printSummary(detail); }, r.detail);
    // A session the model does not explain is not a calibration (docs/design.md).
    if (r.model_fit.checked && !r.model_fit.pass)
      throw SolveError("the model does not fit the session; nothing written:\n" +
                       r.model_fit.message);
    const ExtrinsicsSolution& result = r.solution;
    ResultRecord record = r.record;
    record.gates_source = "spancal solve --max-rms-px";
    for (const auto& c : result.cameras) {
      record.gates.push_back({"max_camera_rms_px", c.camera, c.rms_px, args->max_rms_px, true,
                              c.rms_px <= args->max_rms_px, " px"});
      if (c.rms_px > args->max_rms_px)
        throw SolveError("camera '" + c.camera + "': reprojection RMS " + std::to_string(c.rms_px) +
                         " px exceeds --max-rms-px " + std::to_string(args->max_rms_px) +
                         "; nothing written");
    }
    // Checked before anything is written: a record that cannot be written refuses the solve.
    const std::string record_text = resultRecordToJson(record).dump(1) + "\n";
    writeExtrinsics(s.dir, result, {s.id, utcNowIso8601(), 1});
    std::printf("\nwrote %s and %s\n", (s.dir / kExtrinsicsYaml).c_str(),
                (s.dir / kExtrinsicsJson).c_str());
    writeFileAtomically(s.dir / kResultRecordFile, record_text);
    std::printf("wrote %s (the result record: `spancal report` reads it)\n",
                (s.dir / kResultRecordFile).c_str());
    for (const auto& f : writeRefinedIntrinsics(s.dir, result))
      std::printf("wrote %s (refined intrinsics)\n", f.c_str());
    return 0;
  };
}

}  // namespace spancal::cli
