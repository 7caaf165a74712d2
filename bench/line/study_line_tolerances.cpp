// Accuracy study of method L with real-rig inputs (issue 12; docs/accuracy.md): rendered
// sessions of the paper's rig with the bar placed by hand (as study_line_rendered), whose
// intrinsics and bar spacing, as given to the solver, are drawn from their stated covariance
// around the truth the images were rendered from. For camera 2:
//   exact    — the true inputs, nothing refined (the noise floor);
//   held     — the drawn inputs held fixed, their 1σ in the covariance (consider terms);
//   refined  — the drawn inputs refined with their priors (the default);
// observed RMS error against the RMS predicted 1σ (ratio; goal 0.8-1.25) in rotation and
// translation, and the Cramér-Rao bound of the joint problem with the priors (at the truth, at
// the session's own detection noise), with the first half of the placements and all of them;
// the model-fit gate's false refusals (line_gate.hpp).
//
//   study_line_tolerances [sessions=50] [placements=24] [noise_grey=2.0] [blur_px=0.7]
//                         [supersample=4] [--first N] [--cache DIR] [--render-only] [--diag]
// --cache DIR keeps each session's detections (and the true centroids) in DIR/session_N.txt;
// --first N starts at session N (to split the rendering over processes).
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "calib/core/error.hpp"
#include "calib/line/line_detector.hpp"
#include "calib/line/line_gate.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"
#include "calib/optim/covariance.hpp"

#include "bench/support/command_line.hpp"
#include "bench/support/drawn_inputs.hpp"
#include "bench/support/line_sessions.hpp"

using namespace spancal;
using namespace spancal::study;

namespace {

Detected detect(const LineSimSession& sim) {
  const BarTarget target(sim.input.target);
  std::map<std::string, const LineSimCamera*> cam;
  for (const auto& c : sim.truth) cam[c.name] = &c;
  Detected out;
  for (const auto& im : sim.images) {
    const LineSimCamera& c = *cam.at(im.camera);
    LineDetection d;
    try {
      d = detectBar(im.image, target, c.intrinsics, im.camera, im.placement);
    } catch (const SolveError& x) {
      std::fprintf(stderr, "placement %d, %s: %s\n", im.placement, im.camera.c_str(), x.what());
      continue;
    }
    const Pose T = barInCamera(target, sim.placements[static_cast<size_t>(im.placement)], c);
    std::vector<Eigen::Vector2d> t;
    for (const auto& p : d.view.circles)
      t.push_back(trueBarCentroid(c.intrinsics, T, target.position(p.id), target.diameter(p.id)));
    out.views.push_back(d.view);
    out.truth.push_back(t);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  SessionRunOptions run;
  int sessions = 50, placements = 24, supersample = 4;
  double noise_grey = 2.0, blur_px = 0.7;
  CommandLine cl;
  addSessionRunOptions(cl, run)
      .positional("sessions", sessions)
      .positional("placements", placements)
      .positional("noise_grey", noise_grey)
      .positional("blur_px", blur_px)
      .positional("supersample", supersample);
  if (!cl.parse(argc, argv)) return 2;
  const SessionCache cache(run.cache, false);
  // Stated tolerances (drawn_inputs.hpp): the paper's cameras calibrated separately, the
  // display's pixel pitch.
  const IntrinsicsSigma& isig = kLineIntrinsicsSigma;
  const double spacing_sigma = kLineSpacingSigma;
  std::printf(
      "# method L with drawn inputs: %d rendered sessions x %d placements, noise %.1f grey, blur "
      "%.1f px, supersample %d\n\n",
      sessions, placements, noise_grey, blur_px, supersample);
  std::map<std::string, PoseErrorAcc> acc;
  DetectionErrorSums det_all;
  int failed = 0;
  for (int trial = run.first; trial < run.first + sessions; ++trial) {
    LineSimConfig cfg = renderedFreeSession(trial, placements, noise_grey, blur_px, supersample);
    Detected det;
    const bool cached = cache.read(trial, det);
    cfg.render = !cached;
    LineSimSession sim;
    try {
      sim = simulateLineSession(cfg);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "trial %d: %s\n", trial, e.what());
      continue;
    }
    if (!cached) {
      det = detect(sim);
      cache.write(trial, det);
    }
    if (run.render_only) {
      std::fprintf(stderr, "trial %d rendered\n", trial);
      continue;
    }
    DetectionErrorSums det_session;
    det_session.add(det);
    det_all.add(det_session);
    const double sig = det_session.errorRms();

    for (int used : {placements / 2, placements}) {
      const std::string P = std::to_string(used) + " placements, ";
      LineSolveInput exact = sim.input;
      exact.views.clear();  // the simulation's own (synthetic) views
      for (const auto& v : det.views)
        if (v.placement < used) exact.views.push_back(v);
      std::map<std::string, Pose> T_true;
      for (const auto& c : sim.truth) T_true[c.name] = c.T_base_cam;
      std::vector<BarPlacement> P_true;
      for (const auto& p : sim.placements) P_true.push_back(p.truth);

      // The inputs as given: drawn from the stated covariance around the truth.
      std::mt19937_64 rng(cfg.seed * 31u);
      std::normal_distribution<double> N;
      LineSolveInput given = exact;
      for (auto& c : given.cameras) {
        drawIntrinsics(c.intrinsics, isig, rng, N);
        given.uncertainty.intrinsics[c.name] = diagonalCovariance(isig);
      }
      given.target.spacing_mm *= 1 + spacing_sigma * N(rng);
      given.target.diameter_mm *= given.target.spacing_mm / exact.target.spacing_mm;
      given.target.marker_diameter_mm *= given.target.spacing_mm / exact.target.spacing_mm;
      given.uncertainty.spacing_scale_sigma = spacing_sigma;

      const Pose& truth = T_true.at("cam2");
      try {
        const LineSolveReport ex = solveLineDetailed(exact);
        acc[P + "exact inputs"].add(truth, posesOf(ex.adjusted).at("cam2"),
                                    ex.adjusted.cameras[1].covariance);
        LineSolveOptions held;
        held.bundle.refine_intrinsics = held.bundle.refine_spacing = false;
        const LineSolveReport h = solveLineDetailed(given, held);
        acc[P + "drawn inputs, held (1σ with consider terms)"].add(
            truth, posesOf(h.adjusted).at("cam2"), h.adjusted.cameras[1].covariance);
        const LineSolveReport r = solveLineDetailed(given);
        PoseErrorAcc& ar = acc[P + "drawn inputs, refined (default)"];
        ar.add(truth, posesOf(r.adjusted).at("cam2"), r.adjusted.cameras[1].covariance);
        const LineGate gate = checkLineModelFit(given, r);
        if (!gate.pass) {
          ++ar.refused;
          std::fprintf(stderr, "trial %d, %d placements refused: %s\n", trial, used,
                       gate.message().c_str());
        }
        const BarTarget target(exact.target);
        LineUncertainty u = given.uncertainty;
        acc[P + "CRB with the priors (at the truth)"].addPredicted(
            lineCramerRao(target, exact.cameras, "cam1", exact.views, T_true, P_true, sig, true, u)
                .at("cam2"));
        acc[P + "CRB, exact inputs"].addPredicted(
            lineCramerRao(target, exact.cameras, "cam1", exact.views, T_true, P_true, sig, true)
                .at("cam2"));
        if (run.diag) {
          const PoseDifference d = poseDifference(truth, posesOf(r.adjusted).at("cam2"));
          const Matrix6d& Cr = r.adjusted.cameras[1].covariance;
          std::fprintf(
              stderr,
              "trial %d, %d pl: det %.5f px, exact σ0 %.5f, held σ0 %.5f, refined σ0 %.5f (%d "
              "passes); refined %.2f″ %.4f mm, 1σ %.2f″ %.4f mm; budget noise %.4f "
              "intrinsics %.4f spacing %.4f mm\n",
              trial, used, sig, ex.adjusted.sigma0_px, h.adjusted.sigma0_px, r.adjusted.sigma0_px,
              r.refined.passes, d.rotation_arcsec, d.translation_mm,
              std::sqrt(Cr.topLeftCorner<3, 3>().trace()) * kRadToArcsec,
              std::sqrt(Cr.bottomRightCorner<3, 3>().trace()),
              r.budget.empty() ? 0 : r.budget[0].noise_mm,
              r.budget.empty() ? 0 : r.budget[0].intrinsics_mm,
              r.budget.empty() ? 0 : r.budget[0].target_mm);
        }
      } catch (const std::exception& e) {
        ++failed;
        std::fprintf(stderr, "trial %d: %s\n", trial, e.what());
      }
    }
    std::fprintf(stderr, "trial %d done\n", trial);
  }
  if (run.render_only) return 0;
  std::printf("detection error vs true area centroid: %.4f px RMS per axis; %d sessions failed\n\n",
              det_all.errorRms(), failed);
  printPoseErrorTable(acc);
  return 0;
}
