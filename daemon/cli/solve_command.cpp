#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "calib/controller/calibration_method.hpp"
#include "calib/core/error.hpp"
#include "calib/core/intrinsic_names.hpp"
#include "calib/io/atomic_file.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "calib/io/intrinsics_file.hpp"
#include "daemon/cli/commands.hpp"
#include "daemon/cli/progress.hpp"
#include "daemon/common/revision_files.hpp"

namespace spancal::cli {

namespace {

using daemon::RevisionContent;
using daemon::revisionContent;

struct SolveArgs {
  std::string dir;
  std::string out;  // the calibration's files (empty: DIR)
  double max_rms_px = 1.0;
  bool no_leave_one_out = false;
  bool centre_model = false;
};

void printDetections(const std::vector<RecordView>& views) {
  std::printf("detections:\n");
  for (const auto& d : views) {
    if (d.found && d.centre_sigma_px > 0)
      std::printf("  placement %3d  %-8s %2d circles  (centre 1σ %.3f px)\n", d.placement + 1,
                  d.camera.c_str(), d.circles, d.centre_sigma_px);
    else if (d.found)  // a detector that predicts no per-point 1σ: none is claimed
      std::printf("  placement %3d  %-8s %2d points\n", d.placement + 1, d.camera.c_str(),
                  d.circles);
    else
      std::printf("  placement %3d  %-8s REFUSED: %s\n", d.placement + 1, d.camera.c_str(),
                  d.reason.c_str());
  }
}

// Free views (issue 24): each one's detection, then how many each camera's intrinsics took.
void printFreeViews(const ResultRecord& r) {
  if (r.free_views.empty()) return;
  std::printf("free views:\n");
  for (const auto& f : r.free_views)
    if (f.found)
      std::printf("  free view %3d  %-8s %2d circles\n", f.index + 1, f.camera.c_str(), f.circles);
    else
      std::printf("  free view %3d  %-8s REFUSED: %s\n", f.index + 1, f.camera.c_str(),
                  f.reason.c_str());
  for (const auto& c : r.inputs)
    if (c.free_views > 0)
      std::printf("  %-8s %d free view(s) handed to the solve\n", c.name.c_str(), c.free_views);
}

// The final solution per camera; "vs" is its translation change from the first stage.
void printCameras(const ResultRecord& r) {
  const ExtrinsicsSolution& sol = r.solution;
  const RecordStage* first = r.stages.size() >= 2 ? &r.stages.front() : nullptr;
  int fitted = 0;
  for (const auto& v : r.views) fitted += v.fitted;
  std::printf("\nextrinsics T_base_cam (base %s), %s over %d views", sol.base_camera.c_str(),
              r.stages.empty() ? sol.method.c_str() : r.stages.back().name.c_str(), fitted);
  if (first) std::printf(" (vs the %s)", first->name.c_str());
  std::printf(":\n  %-8s %28s %22s %22s %8s %10s\n", "camera", "translation mm", "1σ mm",
              "1σ arcsec", "rms px", "vs first");
  for (const auto& c : sol.cameras) {
    const Eigen::Vector3d t = c.T_base_cam.translation();
    double moved = 0;
    if (first)
      for (const auto& sc : first->cameras)
        if (sc.camera == c.camera) moved = sc.translation_change_mm;
    std::printf(
        "  %-8s (%9.3f %8.3f %8.3f) (%6.3f %6.3f %6.3f) (%6.2f %6.2f %6.2f) %8.4f %7.3f mm\n",
        c.camera.c_str(), t.x(), t.y(), t.z(), c.sigma_translation_mm.x(),
        c.sigma_translation_mm.y(), c.sigma_translation_mm.z(), c.sigma_rotation_arcsec.x(),
        c.sigma_rotation_arcsec.y(), c.sigma_rotation_arcsec.z(), c.rms_px, moved);
  }
  std::printf("  sigma0 %.4f px, dof %d\n", sol.sigma0_px, sol.dof);
}

void printStages(const std::vector<RecordStage>& stages) {
  if (stages.empty()) return;
  std::printf("\nstages (rms; the final T_base_cam's change from the stage's):\n");
  for (const auto& st : stages)
    for (size_t k = 0; k < st.cameras.size(); ++k) {
      const auto& c = st.cameras[k];
      std::printf("  %-18s %-8s %8.4f px %9.4f mm %8.2f arcsec\n", k == 0 ? st.name.c_str() : "",
                  c.camera.c_str(), c.rms_px, c.translation_change_mm, c.rotation_change_arcsec);
    }
}

// The inputs with a stated 1σ as the adjustment left them (none refined: nothing printed).
void printRefined(const ResultRecord& r) {
  const RecordRefinedInputs& ref = r.refined;
  if (ref.passes == 0) return;
  std::printf(
      "\nrefined inputs (shift in units of their prior 1σ; %d passes, image residuals weighted "
      "with σ %.4f px):\n",
      ref.passes, ref.residual_sigma_px);
  for (const auto& c : r.solution.cameras) {
    if (!c.intrinsics_refined) continue;
    std::printf("  %-8s", c.camera.c_str());
    for (size_t i = 0; i < 10; ++i)
      if (c.intrinsics_shift_sigma[i] != 0)
        std::printf(" %s %+.2fσ", kIntrinsicNames[i], c.intrinsics_shift_sigma[i]);
    std::printf("\n");
  }
  for (size_t g = 1; g < ref.group_offsets_mm.size(); ++g)
    std::printf("  rod group %zu offset %.4f mm (%+.2fσ)\n", g, ref.group_offsets_mm[g],
                g < ref.group_offset_shift_sigma.size() ? ref.group_offset_shift_sigma[g] : 0.0);
  std::printf("  scale of %s %.7f (%+.2fσ)\n", calibrationMethod(r.method).targetName().c_str(),
              ref.target_scale, ref.target_scale_shift_sigma);
}

// Every non-base camera's 1σ by source (a method without a rod has 0 there).
void printBudget(const ExtrinsicsSolution& sol) {
  bool header = false;
  for (const auto& c : sol.cameras) {
    if (!c.has_budget) continue;
    if (!header)
      std::printf("\nerror budget (1σ, mm / arcsec): noise, intrinsics, rod, target = total\n");
    header = true;
    const ErrorBudget& b = c.budget;
    std::printf("  %-8s %.4f/%.2f  %.4f/%.2f  %.4f/%.2f  %.4f/%.2f = %.4f/%.2f\n", b.camera.c_str(),
                b.noise_mm, b.noise_arcsec, b.intrinsics_mm, b.intrinsics_arcsec, b.rod_mm,
                b.rod_arcsec, b.target_mm, b.target_arcsec, b.total_mm, b.total_arcsec);
  }
}

void printModelFit(const RecordModelFit& m) {
  if (!m.checked) {
    std::printf("\nmodel-fit gate: not run\n");
    return;
  }
  std::printf("\nmodel-fit gate: %s", m.pass ? "pass" : "REFUSED");
  if (m.predicted_sigma_px > 0)
    std::printf(" (sigma0 %.4f px, detector predicts %.4f px)", m.sigma0_px, m.predicted_sigma_px);
  std::printf("\n");
  for (const auto& c : m.cameras)
    std::printf("  %-8s sigma0 %.4f px (%.2f× predicted), imaged size %+.3f %%\n", c.camera.c_str(),
                c.sigma0_px, c.chi2_ratio, 100 * c.size_error);
}

void printLeaveOneOut(const RecordLeaveOneOut& l) {
  if (!l.run) return;  // the record's notes say why
  std::printf(
      "\nleave-one-placement-out: prediction rms %.4f px (fitted %.4f px) over %zu placements; "
      "extrinsics move up to %.4f mm / %.2f arcsec\n",
      l.prediction_rms_px, l.fitted_rms_px, l.placements.size() - static_cast<size_t>(l.skipped),
      l.max_shift_mm, l.max_shift_arcsec);
  for (const auto& p : l.placements)
    if (!p.checked)
      std::printf("  placement %d not checked: %s\n", p.placement + 1, p.skipped.c_str());
}

// The method's own check, as the table the report shows.
void printCheckTable(const RecordCheckTable& t) {
  if (t.title.empty()) return;
  std::printf("\n%s:\n", t.title.c_str());
  if (!t.unavailable.empty()) {
    std::printf("  not available: %s\n", t.unavailable.c_str());
    return;
  }
  std::vector<size_t> width(t.columns.size());
  for (size_t i = 0; i < t.columns.size(); ++i) {
    width[i] = t.columns[i].size();
    for (const auto& row : t.rows) width[i] = std::max(width[i], row[i].size());
  }
  const auto line = [&](const std::vector<std::string>& cells) {
    std::string s = " ";
    for (size_t i = 0; i < cells.size() && i < width.size(); ++i)
      s += "  " + std::string(width[i] - std::min(width[i], cells[i].size()), ' ') + cells[i];
    std::printf("%s\n", s.c_str());
  };
  line(t.columns);
  for (const auto& row : t.rows) line(row);
  if (!t.headline.empty()) std::printf("  %s\n", t.headline.c_str());
}

// The offline summary, from the result record alone: the same for every method.
void printSummary(const ResultRecord& r) {
  printDetections(r.views);
  printFreeViews(r);
  printCameras(r);
  printStages(r.stages);
  printRefined(r);
  printBudget(r.solution);
  printModelFit(r.model_fit);
  printLeaveOneOut(r.leave_one_out);
  printCheckTable(r.method_check);
  for (const auto& n : r.notes) std::printf("note: %s\n", n.c_str());
}

// The calibration's files as a committed revision holds them (daemon/common/revision_files.hpp:
// extrinsics.{json,yaml}, a model file per camera, SHA256SUMS), so an offline calibration gives a
// measurement system the same set as the service. The one call of revisionContent here.
RevisionContent offlineRevision(const Session& s, const ResultRecord& record) {
  return revisionContent(record, {s.id, utcNowIso8601(), 1});
}

}  // namespace

Runner addSolveCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "solve",
      "Detect, solve and write DIR/solution.json and the calibration's files (extrinsics.{yaml,"
      "json}, camera_<name>.yaml/.cameramodel, SHA256SUMS) into DIR or --out");
  auto args = std::make_shared<SolveArgs>();
  cmd->add_option("DIR", args->dir, "Session directory (docs/session-format.md)")->required();
  cmd->add_option("--out", args->out,
                  "Folder for the calibration's files (default DIR; created if missing); "
                  "solution.json stays in DIR, where `spancal report` reads it");
  cmd->add_option("--max-rms-px", args->max_rms_px,
                  "Refuse (write nothing) when a camera's reprojection RMS exceeds this");
  cmd->add_flag("--no-leave-one-out", args->no_leave_one_out, "Skip the leave-one-out check");
  cmd->add_flag("--centre-model", args->centre_model,
                "Model centres as projected circle centres (the papers' biased model)");
  return [args]() {
    const Session s = loadSession(args->dir);
    const std::filesystem::path out = args->out.empty() ? s.dir : std::filesystem::path(args->out);
    if (std::filesystem::exists(out) && !std::filesystem::is_directory(out))
      throw InputError("--out " + out.string() + ": exists and is not a folder; give a folder");
    CalibrationOptions o;
    o.leave_one_out = !args->no_leave_one_out;
    o.projected_centre_model = args->centre_model;
    ResultRecord record = [&] {
      Progress p("solve: detecting and solving " + std::to_string(s.placements.size()) +
                 " placements (method " + methodName(s.method) + ")");
      return calibrateSession(s, o).record;
    }();
    printSummary(record);
    // A session the model does not explain is not a calibration (docs/design.md).
    if (record.model_fit.checked && !record.model_fit.pass)
      throw SolveError("the model does not fit the session; nothing written:\n" +
                       record.model_fit.message);
    record.gates_source = "spancal solve --max-rms-px";
    for (const auto& c : record.solution.cameras) {
      record.gates.push_back({"max_camera_rms_px", c.camera, c.rms_px, args->max_rms_px, true,
                              c.rms_px <= args->max_rms_px, " px"});
      if (c.rms_px > args->max_rms_px)
        throw SolveError("camera '" + c.camera + "': reprojection RMS " + std::to_string(c.rms_px) +
                         " px exceeds --max-rms-px " + std::to_string(args->max_rms_px) +
                         "; nothing written");
    }
    // Both made before anything is written: a record or model file that cannot be made refuses
    // the solve.
    const RevisionContent files = offlineRevision(s, record);  // solution.json among them
    const auto record_file =
        std::find_if(files.files.begin(), files.files.end(),
                     [](const auto& f) { return f.first == kResultRecordFile; });
    if (record_file == files.files.end())
      throw std::logic_error("revisionContent() made no " + std::string(kResultRecordFile));
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (!std::filesystem::is_directory(out))
      throw InputError("--out " + out.string() + ": not a folder I can create (" + ec.message() +
                       "); nothing written");
    // SHA256SUMS is the list's last file: until it is written `sha256sum -c` fails on a half-
    // written set.
    std::printf("\n");
    for (const auto& [name, content] : files.files) {
      writeFileAtomically(out / name, content);
      std::printf("wrote %s\n", (out / name).c_str());
    }
    for (const auto& n : files.notes) std::printf("note: %s\n", n.c_str());
    // `spancal report DIR` reads the record in the session folder: the same bytes as the set's.
    std::error_code same_ec;
    if (!std::filesystem::equivalent(out, s.dir, same_ec)) {
      writeFileAtomically(s.dir / kResultRecordFile, record_file->second);
      std::printf("wrote %s (the result record: `spancal report` reads it)\n",
                  (s.dir / kResultRecordFile).c_str());
    }
    for (const auto& f : writeRefinedIntrinsics(out, record.solution))
      std::printf("wrote %s (refined intrinsics)\n", f.c_str());
    return 0;
  };
}

}  // namespace spancal::cli
