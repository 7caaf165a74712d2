// Accuracy study of method R with real-rig inputs (issue 12; docs/accuracy.md): rendered
// sessions whose intrinsics, rod offset and plate scale, as given to the solver, are drawn from
// their stated covariance around the truth the images were rendered from. For 5 and 10
// attitude-varied placements it compares, for camera 2:
//   exact    — the true inputs, nothing refined (the noise floor);
//   held     — the drawn inputs held fixed, their 1σ in the covariance (consider terms);
//   refined  — the drawn inputs refined with their priors (the default);
// observed RMS error against the RMS predicted 1σ (ratio; goal 0.8-1.25), per axis group
// (rotation, translation), the Cramér-Rao bound of the joint problem with the priors, and the
// model-fit gate's false refusals.
//
//   study_rod_tolerances [sessions=50] [noise_grey=2.0] [blur_px=0.8] [supersample=4]
//                        [--first N] [--cache DIR] [--render-only] [--diag]
// --cache DIR keeps each session's detections (and the true centroids) in DIR/session_N.txt and
// reads them back when present, so a solver change is re-measured on the same detections
// without rendering again; --first N starts at session N (split the rendering over processes),
// --render-only stops after detection; --diag prints per-session figures on stderr.
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "calib/detect/circle_grid_detector.hpp"
#include "calib/render/render.hpp"
#include "calib/rod/rod_gate.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/rod/rod_solver.hpp"

#include "bench/support/command_line.hpp"
#include "bench/support/drawn_inputs.hpp"
#include "bench/support/rod_views.hpp"

using namespace spancal;
using namespace spancal::study;

namespace {

Detected renderAndDetect(const RodSimulation& sim, const RodSimOptions& o, double noise_grey,
                         double blur_px, int supersample) {
  const CircleGridTarget target(sim.input.target);
  const PlanarScene scene = sceneFromCircleGrid(target);
  RenderOptions ro;
  ro.noise_sigma = noise_grey;
  ro.blur_sigma_px = blur_px;
  ro.supersample = supersample;
  Detected out;
  for (const TargetView& v : sim.input.views) {
    const RodView where = rodView(sim, v);
    const CircleGridDetection d = renderAndDetectRodView(sim, target, scene, v, where, o.seed, ro);
    if (!d.found()) continue;
    const auto& intr = sim.input.cameras[where.camera].intrinsics;
    TargetView rv = v;
    rv.group = where.group;
    std::vector<Eigen::Vector2d> t;
    for (const auto& c : d.circles) {
      rv.circles.push_back({c.id, c.centre_px, c.centre_sigma_px, c.area_px});
      t.push_back(trueCentroid(intr, where.T_cam_target, target.circle(c.id)));
    }
    out.views.push_back(rv);
    out.truth.push_back(t);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  SessionRunOptions run;
  int sessions = 50, supersample = 4;
  double noise_grey = 2.0, blur_px = 0.8;
  CommandLine cl;
  addSessionRunOptions(cl, run)
      .positional("sessions", sessions)
      .positional("noise_grey", noise_grey)
      .positional("blur_px", blur_px)
      .positional("supersample", supersample);
  if (!cl.parse(argc, argv)) return 2;
  const SessionCache cache(run.cache, true);
  // Stated tolerances (issue 12): a good separate intrinsics calibration, drilled pins, a plate.
  const IntrinsicsSigma& isig = kRodIntrinsicsSigma;
  const double offset_sigma = kRodOffsetSigmaMm, scale_sigma = kRodPlateScaleSigma;
  std::printf(
      "# method R with drawn inputs: %d rendered sessions, noise %.1f grey, blur %.1f px\n\n",
      sessions, noise_grey, blur_px);
  std::map<std::string, PoseErrorAcc> acc;
  DetectionErrorSums det_all;
  for (int trial = run.first; trial < run.first + sessions; ++trial) {
    RodSimOptions o;
    o.cameras = 2;
    o.placements = 10;
    o.seed = 5000 + static_cast<uint64_t>(trial);
    o.tilt_max_deg = 3;  // attitude-varied: tilts as well as rolls about the rod
    RodSimulation sim;
    try {
      sim = simulateRodRig(o);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "trial %d: %s\n", trial, e.what());
      continue;
    }
    Detected det;
    if (!cache.read(trial, det)) {
      det = renderAndDetect(sim, o, noise_grey, blur_px, supersample);
      cache.write(trial, det);
    }
    if (run.render_only) {
      std::fprintf(stderr, "trial %d rendered\n", trial);
      continue;
    }
    DetectionErrorSums det_session;
    det_session.add(det);
    det_all.add(det_session);
    const std::vector<TargetView>& views = det.views;
    // The inputs as given: drawn from the stated covariance around the truth.
    std::mt19937_64 rng(o.seed * 31u);
    std::normal_distribution<double> N;
    RodInput given = sim.input;
    for (auto& c : given.cameras) drawIntrinsics(c.intrinsics, isig, rng, N);
    for (size_t g = 1; g < given.rod.group_offsets_mm.size(); ++g)
      given.rod.group_offsets_mm[g] += offset_sigma * N(rng);
    const double s = 1 + scale_sigma * N(rng);
    for (double* v :
         {&given.target.pitch_x_mm, &given.target.pitch_y_mm, &given.target.large_diameter_mm,
          &given.target.normal_diameter_mm, &given.target.small_diameter_mm})
      *v *= s;
    given.uncertainty.intrinsics.assign(given.cameras.size(), diagonalCovariance(isig));
    given.uncertainty.group_offset_sigma_mm.assign(given.rod.group_offsets_mm.size(), 0);
    for (size_t g = 1; g < given.rod.group_offsets_mm.size(); ++g)
      given.uncertainty.group_offset_sigma_mm[g] = offset_sigma;
    given.uncertainty.plate_scale_sigma = scale_sigma;

    for (int placements : {5, 10}) {
      std::vector<TargetView> used;
      for (const auto& v : views)
        if (v.placement < placements) used.push_back(v);
      const std::string P = std::to_string(placements) + " placements, ";
      RodInput exact = sim.input;
      exact.views = used;
      RodInput g = given;
      g.views = used;
      try {
        const RodSolution ex = solveRodJoint(exact);
        acc[P + "exact inputs"].add(sim.truth.T_base_cam[1], ex.parameters.T_base_cam[1],
                                    ex.extrinsics.cameras[1].covariance);
        RodSolveOptions held;
        held.refine_intrinsics = held.refine_rod_offsets = held.refine_plate_scale = false;
        const RodSolution h = solveRodJoint(g, held);
        acc[P + "drawn inputs, held (1σ with consider terms)"].add(
            sim.truth.T_base_cam[1], h.parameters.T_base_cam[1],
            h.extrinsics.cameras[1].covariance);
        const RodSolution r = solveRodJoint(g);
        PoseErrorAcc& a = acc[P + "drawn inputs, refined (default)"];
        a.add(sim.truth.T_base_cam[1], r.parameters.T_base_cam[1],
              r.extrinsics.cameras[1].covariance);
        const RodGate gate = checkRodModelFit(g, r);
        if (!gate.pass) {
          ++a.refused;
          std::fprintf(stderr, "trial %d, %d placements refused: %s\n", trial, placements,
                       gate.message().c_str());
        }
        // Cramér-Rao bound of the joint problem with the priors, at the truth, at this
        // session's detection noise.
        const double sig = det_session.errorRms();
        acc[P + "CRB with the priors (at the truth)"].addPredicted(
            rodCramerRaoBound(g, sim.truth, sig)[1]);
        if (run.diag) {
          const PoseDifference d =
              poseDifference(sim.truth.T_base_cam[1], r.parameters.T_base_cam[1]);
          const Matrix6d& Cr = r.extrinsics.cameras[1].covariance;
          std::fprintf(stderr,
                       "trial %d, %d pl: det %.5f px, exact σ0 %.5f, refined σ0 %.5f (σ_d %.5f, "
                       "%d passes), gate %.5f pred; refined %.2f″ %.4f mm, 1σ %.2f″ %.4f mm\n",
                       trial, placements, sig, ex.extrinsics.sigma0_px, r.extrinsics.sigma0_px,
                       r.refined.residual_sigma_px, r.refined.passes, gate.predicted_sigma_px,
                       d.rotation_arcsec, d.translation_mm,
                       std::sqrt(Cr.topLeftCorner<3, 3>().trace()) * kRadToArcsec,
                       std::sqrt(Cr.bottomRightCorner<3, 3>().trace()));
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "trial %d, %d placements: %s\n", trial, placements, e.what());
      }
    }
    std::fprintf(stderr, "trial %d done\n", trial);
  }
  if (run.render_only) return 0;
  std::printf(
      "detection error vs true area centroid: %.4f px RMS per axis (detector's predicted σ: "
      "%.4f px RMS)\n\n",
      det_all.errorRms(), det_all.predictedRms());
  printPoseErrorTable(acc);
  return 0;
}
