#include <cstdio>
#include <iostream>
#include <string>
#include <tuple>

#include "calib/core/error.hpp"
#include "calib/sim/rod_session.hpp"
#include "daemon/cli/commands.hpp"
#include "daemon/cli/result_source.hpp"

namespace spancal::cli {

Runner addCompareCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "compare", "Error of a session's extrinsics against its ground truth (simulated sessions)");
  auto dir = std::make_shared<std::string>();
  auto max_mm = std::make_shared<double>(-1);
  auto max_sigma = std::make_shared<double>(5);
  auto revision = std::make_shared<std::string>();
  cmd->add_option("DIR", *dir,
                  "Session directory (its ground truth; its solution.json unless --revision)")
      ->required();
  cmd->add_option("--revision", *revision,
                  "Compare a committed revision instead (its folder, a file in it, or spancald's "
                  "[output] dir): its result record");
  cmd->add_option("--max-translation-mm", *max_mm,
                  "Exit 1 when any camera's translation error exceeds this (-1: no limit)");
  cmd->add_option("--max-sigma", *max_sigma,
                  "Exit 1 when any camera's rotation or translation error exceeds this many "
                  "predicted 1σ (-1: no limit)");
  return [dir, max_mm, max_sigma, revision]() {
    namespace fs = std::filesystem;
    const fs::path d(*dir);
    const GroundTruth truth = readGroundTruth(d / kGroundTruthFile);
    // The result record's solution, as every consumer reads it (result_source.hpp).
    const ResultSource result =
        readResultSource(revision->empty() ? d : fs::path(*revision), "compare");
    const ExtrinsicsSolution& sol = result.record.solution;
    // Truth is in the frame of its first camera; the result in its base camera's frame.
    auto truthIndex = [&](const std::string& name) {
      for (size_t k = 0; k < truth.cameras.size(); ++k)
        if (truth.cameras[k] == name) return k;
      throw InputError((d / kGroundTruthFile).string() + ": no camera '" + name + "'");
    };
    const Pose T_truth0_base = truth.T_base_cam[truthIndex(sol.base_camera)];
    // Translation first, as every place that shows a camera's 1σ (docs/conventions.md).
    std::printf("%-8s %12s %12s %10s %14s %14s %10s\n", "camera", "t err mm", "1σ mm", "t/1σ",
                "rot err arcsec", "1σ arcsec", "rot/1σ");
    bool ok = true;
    std::string failures;
    for (const auto& c : sol.cameras) {
      if (c.camera == sol.base_camera) continue;
      const Pose T_true = T_truth0_base.inverse() * truth.T_base_cam[truthIndex(c.camera)];
      const PoseDifference e = poseDifference(T_true, c.T_base_cam);
      const CameraSigma one = cameraSigma(c);
      const double sigma_t = one.translation_mm, sigma_r = one.rotation_arcsec;
      const double ratio_t = sigma_t > 0 ? e.translation_mm / sigma_t : 0.0;
      const double ratio_r = sigma_r > 0 ? e.rotation_arcsec / sigma_r : 0.0;
      std::printf("%-8s %12.4f %12.4f %10.2f %14.2f %14.2f %10.2f\n", c.camera.c_str(),
                  e.translation_mm, sigma_t, ratio_t, e.rotation_arcsec, sigma_r, ratio_r);
      if (*max_mm >= 0 && e.translation_mm > *max_mm)
        failures += "\n  " + c.camera + ": translation error " + std::to_string(e.translation_mm) +
                    " mm > " + std::to_string(*max_mm) + " mm";
      // No predicted σ (0) makes every error infinitely many σ: refused too.
      for (const auto& [what, err, sigma, ratio] :
           {std::tuple{"translation", e.translation_mm, sigma_t, ratio_t},
            std::tuple{"rotation", e.rotation_arcsec, sigma_r, ratio_r}}) {
        if (*max_sigma < 0) break;
        if (sigma <= 0 && err > 0)
          failures += "\n  " + c.camera + ": " + what + " error with no predicted 1σ";
        else if (ratio > *max_sigma)
          failures += "\n  " + c.camera + ": " + what + " error " + std::to_string(ratio) +
                      " σ > " + std::to_string(*max_sigma) + " σ";
      }
    }
    ok = failures.empty();
    std::printf(
        "(errors of T_base_cam against the rendered rig; 1σ is the solver's predicted "
        "uncertainty, the 3-D norm of the per-axis 1σ as the gates judge it)\n");
    if (!ok) std::fprintf(stderr, "spancal compare: beyond the limits:%s\n", failures.c_str());
    return ok ? 0 : 1;
  };
}

}  // namespace spancal::cli
