// spancal verify: has the rig moved? A check session against a committed revision (calib/check),
// read through readCommittedResult, or a solved session (result_source.hpp): its result record's
// camera models, T_base_cam and covariances. Reads both, writes only DIR/check.json.
#include <cmath>
#include <cstdio>

#include "calib/check/check_session.hpp"
#include "calib/controller/calibration_method.hpp"
#include "calib/core/error.hpp"
#include "calib/io/atomic_file.hpp"
#include "daemon/cli/commands.hpp"
#include "daemon/cli/result_source.hpp"

namespace spancal::cli {

namespace {

struct VerifyArgs {
  std::string dir, against;
  double false_alarm = 0.001;  // measured false alarms at this rate: docs/check.md
  int min_points = 12;
  int min_bar_points = 6;
};

}  // namespace

Runner addVerifyCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "verify",
      "Check a session of 1-3 placements against the committed extrinsics (has the rig moved?); "
      "exit 0 holds, 3 moved or does not fit, 4 cannot tell");
  auto args = std::make_shared<VerifyArgs>();
  cmd->add_option("DIR", args->dir, "Check session directory (docs/session-format.md)")->required();
  cmd->add_option("--against", args->against,
                  "The calibration to check: a committed revision (its folder history/rNNNNNN, a "
                  "file in it, or spancald's [output] dir for the current one) or a session "
                  "solved by `spancal solve`")
      ->required();
  cmd->add_option("--false-alarm", args->false_alarm,
                  "Probability that an unmoved rig is reported moved, per check")
      ->check(CLI::Range(1e-9, 0.5))
      ->capture_default_str();
  cmd->add_option("--min-points", args->min_points,
                  "Method R: circles a camera must show to be checked at all")
      ->check(CLI::Range(4, 100000))
      ->capture_default_str();
  cmd->add_option("--min-bar-points", args->min_bar_points,
                  "Method L: bar points a camera must show to be checked at all")
      ->check(CLI::Range(3, 100000))
      ->capture_default_str();
  return [args]() {
    const Session s = loadSession(args->dir);
    const ResultSource result = readResultSource(args->against, "verify");
    const ExtrinsicsSolution& committed = result.record.solution;
    const std::string record_file = result.file.string();
    const int revision = result.revision;
    RigCheckOptions opt;
    opt.false_alarm_rate = args->false_alarm;
    opt.min_points = args->min_points;
    opt.min_bar_points = args->min_bar_points;
    const SessionCheck c = checkSession(s, committed, opt);
    for (const auto& d : c.detections)
      if (!d.detection.found)
        std::printf("placement %d, %s: %s not found: %s\n", d.placement, d.camera.c_str(),
                    calibrationMethod(s.method).targetName().c_str(), d.detection.reason.c_str());
    for (const auto& n : c.check.notes) std::printf("note: %s\n", n.c_str());
    for (const auto& cc : c.check.cameras) {
      std::printf("%s\n", cc.message.c_str());
      if (cc.verdict == CheckVerdict::CannotTell) continue;
      std::printf("    residual RMS %.4f px with the committed extrinsics, %.4f px fitted\n",
                  cc.fixed_rms_px, cc.free_rms_px);
      if (cc.fit_tested)
        std::printf("    residual scale %.4f px against %.4f px (%s): %.2f× (limit %.2f×)\n",
                    cc.fit_sigma_px, cc.fit_reference_sigma_px, cc.fit_reference.c_str(),
                    std::sqrt(cc.fit_ratio), std::sqrt(cc.fit_limit));
      else
        std::printf("    fit %s\n", cc.fit_reference.c_str());
      if (cc.change_determined)
        std::printf(
            "    change %.4f mm (1σ %.4f) / %.2f″ (1σ %.2f), %.2fσ against a limit of %.2fσ"
            " (%d of 6 directions determined)\n",
            cc.translation_mm, cc.sigma_translation_mm, cc.rotation_arcsec,
            cc.sigma_rotation_arcsec, cc.mahalanobis, cc.mahalanobis_limit, cc.change_dof);
    }
    std::printf("%s (revision %d, %d placement%s, false-alarm rate %.3g)\n",
                c.check.summary.c_str(), revision, c.check.placements,
                c.check.placements == 1 ? "" : "s", opt.false_alarm_rate);
    writeFileAtomically(std::filesystem::path(args->dir) / "check.json",
                        checkToJson(c, record_file, revision).dump(2) + "\n", 0644);
    switch (c.check.verdict) {
      case CheckVerdict::Holds:
        return 0;
      case CheckVerdict::Moved:
      case CheckVerdict::DoesNotFit:
        return 3;
      case CheckVerdict::CannotTell:
        return 4;
    }
    return 4;
  };
}

}  // namespace spancal::cli
