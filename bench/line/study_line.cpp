// Method L accuracy study: seeded trials of the paper's set-up (2 cameras, 40 placements),
// printed as Markdown. Usage: study_line [trials=20] [noise_px=0.02] [placements=40]
// [diameter_mm=6]
//
// Reports: linear vs adjusted error against the truth, 3-point cross-ratio vs all-point
// completion, predicted 1 sigma vs observed scatter vs the Cramer-Rao bound, the paper's
// evaluation metric next to its 0.041 mm, the size and effect of the (unmodelled) area-centroid
// bias of the LCD's discs, and a leave-one-placement-out prediction on one trial.
#include <chrono>
#include <cmath>
#include <cstdio>

#include "calib/line/line_checks.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"
#include "calib/optim/covariance.hpp"

#include "bench/support/command_line.hpp"

using namespace spancal;
using namespace spancal::study;

namespace {

struct Acc {
  double ss = 0;
  int n = 0;
  void add(double v) { ss += v * v, ++n; }
  double rms() const { return n ? std::sqrt(ss / n) : 0; }
};

struct ErrAcc {
  Acc rot, tr;
  void add(const PoseDifference& d) { rot.add(d.rotation_arcsec), tr.add(d.translation_mm); }
};

PoseDifference err(const ExtrinsicsSolution& s, const LineSimSession& sim) {
  return poseDifference(sim.truth[1].T_base_cam, posesOf(s).at("cam2"));
}

}  // namespace

int main(int argc, char** argv) {
  int trials = 20, placements = 40;
  double noise = 0.02, diameter = 6.0;  // diameter: circle diameter, mm
  if (!CommandLine()
           .positional("trials", trials)
           .positional("noise_px", noise)
           .positional("placements", placements)
           .positional("diameter_mm", diameter)
           .parse(argc, argv))
    return 2;

  ErrAcc lin_all, lin_cr, adj_all, adj_cr, adj_bias, adj_disc, adj_huber;
  Acc pred_rot, pred_tr, crb_rot, crb_tr, metric, metric_true, metric_bias, bias_px, solve_ms;
  Acc sigma0;
  for (int t = 0; t < trials; ++t) {
    LineSimConfig cfg;
    cfg.seed = 1000 + static_cast<std::uint64_t>(t);
    cfg.noise_px = noise;
    cfg.placements = placements;
    cfg.target.diameter_mm = diameter;
    cfg.target.marker_diameter_mm = 1.5 * diameter;
    cfg.centre = SimCentreModel::ProjectedCentre;
    const LineSimSession sim = simulateLineSession(cfg);
    const BarTarget target(sim.input.target);
    LineSolveOptions point;
    point.bundle.disc_centroid_model = false;

    const auto t0 = std::chrono::steady_clock::now();
    const LineSolveReport all = solveLineDetailed(sim.input, point);
    solve_ms.add(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    LineSolveOptions cr = point;
    cr.linear.completion = CompletionMethod::CrossRatio3;
    const LineSolveReport three = solveLineDetailed(sim.input, cr);
    lin_all.add(err(all.linear, sim));
    lin_cr.add(err(three.linear, sim));
    adj_all.add(err(all.adjusted, sim));
    adj_cr.add(err(three.adjusted, sim));
    LineSolveOptions hub = point;
    hub.bundle.huber_px = 3 * noise;
    adj_huber.add(err(solveLineDetailed(sim.input, hub).adjusted, sim));
    sigma0.add(all.adjusted.sigma0_px);

    const auto& cov = all.adjusted.cameras[1].covariance;
    pred_rot.add(std::sqrt(cov.topLeftCorner<3, 3>().trace()) * kRadToArcsec);
    pred_tr.add(std::sqrt(cov.bottomRightCorner<3, 3>().trace()));
    std::map<std::string, Pose> T_true;
    for (const auto& c : sim.truth) T_true[c.name] = c.T_base_cam;
    std::vector<BarPlacement> P_true;
    for (const auto& p : sim.placements) P_true.push_back(p.truth);
    const auto crb = lineCramerRao(target, sim.input.cameras, "cam1", sim.input.views, T_true,
                                   P_true, noise, false);
    crb_rot.add(std::sqrt(crb.at("cam2").topLeftCorner<3, 3>().trace()) * kRadToArcsec);
    crb_tr.add(std::sqrt(crb.at("cam2").bottomRightCorner<3, 3>().trace()));

    metric.add(
        checkPointDistances(target, sim.input.cameras, posesOf(all.adjusted), sim.evaluation_views)
            .rms_mm);
    metric_true.add(
        checkPointDistances(target, sim.input.cameras, T_true, sim.evaluation_views).rms_mm);

    // The same trial measured as a blob detector would: area centroids of the discs.
    LineSimConfig bc = cfg;
    bc.centre = SimCentreModel::AreaCentroid;
    const LineSimSession bsim = simulateLineSession(bc);
    LineSimConfig bc0 = bc;
    bc0.noise_px = 0;
    const LineSimSession b0 = simulateLineSession(bc0);
    for (size_t v = 0; v < b0.input.views.size(); ++v) {
      const auto& view = b0.input.views[v];
      const auto& cam = view.camera == "cam1" ? sim.truth[0] : sim.truth[1];
      const auto& pl = b0.placements[static_cast<size_t>(view.placement)];
      for (const auto& p : view.circles)
        bias_px.add((p.centre_px - cam.intrinsics.project(cam.T_base_cam.inverse() *
                                                          pl.truth.point(target.position(p.id))))
                        .norm());
    }
    const LineSolveReport biased = solveLineDetailed(bsim.input, point);
    adj_bias.add(err(biased.adjusted, bsim));
    adj_disc.add(err(solveLineDetailed(bsim.input).adjusted, bsim));  // default: disc model
    metric_bias.add(checkPointDistances(target, bsim.input.cameras, posesOf(biased.adjusted),
                                        bsim.evaluation_views)
                        .rms_mm);
  }

  std::printf("## Method L study: %d trials, %d placements, noise %.3f px per coordinate\n\n",
              trials, placements, noise);
  std::printf(
      "Paper's rig (Table 1 intrinsics, camera 2 at -t of Table 2), 21-point bar, cam1 points "
      "1-10, cam2 points 12-21.\n");
  std::printf(
      "Errors are RMS over trials of the rotation angle (arcsec) and translation distance (mm) of "
      "T_base_cam2 against the truth.\n\n");
  std::printf("| estimate | rotation (\") | translation (mm) |\n|---|---|---|\n");
  std::printf("| linear, all-point completion (default) | %.2f | %.4f |\n", lin_all.rot.rms(),
              lin_all.tr.rms());
  std::printf("| linear, 3-point cross-ratio (paper) | %.2f | %.4f |\n", lin_cr.rot.rms(),
              lin_cr.tr.rms());
  std::printf("| adjusted from all-point linear | %.3f | %.5f |\n", adj_all.rot.rms(),
              adj_all.tr.rms());
  std::printf("| adjusted from 3-point linear | %.3f | %.5f |\n", adj_cr.rot.rms(),
              adj_cr.tr.rms());
  std::printf("| adjusted, Huber loss (3 sigma) | %.3f | %.5f |\n", adj_huber.rot.rms(),
              adj_huber.tr.rms());
  std::printf("| predicted 1 sigma (covariance x sigma0^2, RMS over trials) | %.3f | %.5f |\n",
              pred_rot.rms(), pred_tr.rms());
  std::printf("| Cramer-Rao bound at %.3f px | %.3f | %.5f |\n", noise, crb_rot.rms(),
              crb_tr.rms());
  std::printf("| observed / bound | %.2f | %.2f |\n\n", adj_all.rot.rms() / crb_rot.rms(),
              adj_all.tr.rms() / crb_tr.rms());
  std::printf(
      "sigma0 (RMS over trials): %.4f px; whole solve (linear + adjustment + covariance): %.1f ms "
      "RMS per trial\n\n",
      sigma0.rms(), solve_ms.rms());
  std::printf(
      "Paper's evaluation (3 new placements, points 8-14 seen by both cameras, all 21 pairs "
      "each):\n");
  std::printf("| | RMS distance error (mm) |\n|---|---|\n");
  std::printf(
      "| paper (real data) | 0.041 |\n| calibrated extrinsics | %.4f |\n| true extrinsics | %.4f "
      "|\n",
      metric.rms(), metric_true.rms());
  std::printf("| calibrated from area centroids (bias unmodelled) | %.4f |\n\n", metric_bias.rms());
  std::printf(
      "Area-centroid (perspective) bias of the LCD discs (%.1f mm, markers %.1f mm, plane tilted "
      "up to 30 deg about the bar): %.4f px RMS.\n",
      diameter, 1.5 * diameter, bias_px.rms());
  std::printf(
      "Adjusted error with area-centroid measurements, bias not modelled: %.3f\" %.5f mm (vs "
      "%.3f\" %.5f mm unbiased).\n\n",
      adj_bias.rot.rms(), adj_bias.tr.rms(), adj_all.rot.rms(), adj_all.tr.rms());

  std::printf(
      "Adjusted error with area-centroid measurements and the disc-centroid model (roll per "
      "placement): %.3f\" %.5f mm.\n\n",
      adj_disc.rot.rms(), adj_disc.tr.rms());

  LineSimConfig cfg;
  cfg.seed = 1000;
  cfg.noise_px = noise;
  cfg.placements = placements;
  cfg.centre = SimCentreModel::ProjectedCentre;
  const LineSimSession sim = simulateLineSession(cfg);
  LineSolveOptions point;
  point.bundle.disc_centroid_model = false;
  const LineSolveReport rep = solveLineDetailed(sim.input, point);
  const LeaveOneOutCheck loo = leaveOnePlacementOut(sim.input, point, rep);
  double worst_t = 0, worst_r = 0;
  for (const auto& p : loo.placements)
    worst_t = std::max(worst_t, p.translation_change_mm),
    worst_r = std::max(worst_r, p.rotation_change_arcsec);
  std::printf(
      "Leave-one-placement-out (trial 0, %zu placements): predicted residual %.4f px RMS per point "
      "vs fitted %.4f px; largest change of the extrinsics %.3f\" %.4f mm.\n",
      loo.placements.size(), loo.predicted_rms_px, loo.fitted_rms_px, worst_r, worst_t);
  return 0;
}
