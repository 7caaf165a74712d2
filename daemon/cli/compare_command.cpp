#include <cstdio>
#include <iostream>

#include "calib/core/error.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "calib/sim/rod_session.hpp"
#include "daemon/cli/commands.hpp"

namespace spancal::cli {

Runner addCompareCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "compare", "Error of a session's extrinsics against its ground truth (simulated sessions)");
  auto dir = std::make_shared<std::string>();
  auto max_mm = std::make_shared<double>(-1);
  cmd->add_option("DIR", *dir, "Session directory")->required();
  cmd->add_option("--max-translation-mm", *max_mm,
                  "Exit 1 when any camera's translation error exceeds this");
  return [dir, max_mm]() {
    const std::filesystem::path d(*dir);
    const GroundTruth truth = readGroundTruth(d / kGroundTruthFile);
    const ExtrinsicsSolution sol = readExtrinsicsJson(d / kExtrinsicsJson);
    // Truth is in the frame of its first camera; the result in its base camera's frame.
    auto truthIndex = [&](const std::string& name) {
      for (size_t k = 0; k < truth.cameras.size(); ++k)
        if (truth.cameras[k] == name) return k;
      throw InputError((d / kGroundTruthFile).string() + ": no camera '" + name + "'");
    };
    const Pose T_truth0_base = truth.T_base_cam[truthIndex(sol.base_camera)];
    std::printf("%-8s %14s %14s %12s %12s %12s\n", "camera", "rot err arcsec", "1σ arcsec",
                "t err mm", "1σ mm", "err/1σ");
    bool ok = true;
    for (const auto& c : sol.cameras) {
      if (c.camera == sol.base_camera) continue;
      const Pose T_true = T_truth0_base.inverse() * truth.T_base_cam[truthIndex(c.camera)];
      const PoseDifference e = poseDifference(T_true, c.T_base_cam);
      const double sigma_t = c.sigma_translation_mm.norm();
      std::printf("%-8s %14.2f %14.2f %12.4f %12.4f %12.2f\n", c.camera.c_str(), e.rotation_arcsec,
                  c.sigma_rotation_arcsec.norm(), e.translation_mm, sigma_t,
                  sigma_t > 0 ? e.translation_mm / sigma_t : 0.0);
      ok = ok && (*max_mm < 0 || e.translation_mm <= *max_mm);
    }
    std::printf(
        "(errors of T_base_cam against the rendered rig; 1σ is the solver's predicted "
        "uncertainty, norm over the three axes)\n");
    return ok ? 0 : 1;
  };
}

}  // namespace spancal::cli
