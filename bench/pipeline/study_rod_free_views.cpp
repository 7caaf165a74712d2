// Accuracy study of method R with free views of the plate per camera (issue 24; docs/accuracy.md):
// rendered sessions of 5 attitude-varied placements plus, per camera, up to 25 views of the
// plate held freely in front of it (calib/rod/rod_simulation.hpp: simulateFreeViews). For
// camera 2 it compares the observed error with the predicted 1σ (ratio; requirement 0.8-1.25)
// and with the exact-input error (goal ≤ 1.5×), for:
//   exact inputs, no free views (the floor);
//   intrinsics drawn from their stated 1σ (a good separate calibration), that 1σ stated, refined,
//     with 0 / 5 / 10 / 15 / 25 free views per camera, and with 15 at a tilt of 15° instead of 40°;
//   nominal intrinsics only (focal length 2 % off, centre at the image centre, no distortion; no
//     1σ) with 10 / 15 / 25 free views per camera.
//
//   study_rod_free_views [sessions=30] [noise_grey=2.0] [blur_px=0.8] [supersample=4]
//                        [--first N] [--diag]
// Free views are detected with the camera's true intrinsics (they only gate the grid fit).
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "calib/detect/circle_grid_detector.hpp"
#include "calib/render/render.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/rod/rod_solver.hpp"

#include "bench/support/command_line.hpp"
#include "bench/support/drawn_inputs.hpp"
#include "bench/support/rod_views.hpp"

using namespace spancal;
using namespace spancal::study;

namespace {

struct Rendered {
  std::vector<TargetView> views;
  std::vector<FreeView> free;      // tilt 40°, 25 per camera
  std::vector<FreeView> free_low;  // tilt 15°, 15 per camera
  DetectionErrorSums detection;    // placement and free views
  int refused = 0;                 // views in which the plate was not found
};

CircleObservations detectFree(const CameraIntrinsics& K, const CircleGridTarget& target,
                              const PlanarScene& scene, const Pose& T, RenderOptions ro,
                              std::uint64_t seed, Detected& truth) {
  ro.seed = seed;
  CircleGridDetectorOptions dopt;
  dopt.camera = K;
  const CircleGridDetection d = detectCircleGrid(render(K, T, scene, ro), target, dopt);
  CircleObservations out;
  if (!d.found()) return out;
  TargetView tv;
  std::vector<Eigen::Vector2d> t;
  for (const auto& c : d.circles) {
    out.push_back({c.id, c.centre_px, c.centre_sigma_px, c.area_px});
    t.push_back(trueCentroid(K, T, target.circle(c.id)));
  }
  double worst = 0;
  for (size_t i = 0; i < out.size(); ++i) worst = std::max(worst, (out[i].centre_px - t[i]).norm());
  if (worst > 0.5)
    std::fprintf(stderr, "free view seed %llu: %zu circles, worst detection error %.2f px\n",
                 static_cast<unsigned long long>(seed), out.size(), worst);
  tv.circles = out;
  truth.views.push_back(tv);
  truth.truth.push_back(t);
  return out;
}

// Renders and detects the free views of `sim` (whose truth holds their poses) into `out`.
void renderFree(const RodSimulation& sim, const CircleGridTarget& target, const PlanarScene& scene,
                const RenderOptions& ro, std::uint64_t seed, std::vector<FreeView>& out,
                Rendered& r) {
  Detected truth;
  for (size_t fi = 0; fi < sim.input.free_views.size(); ++fi) {
    const FreeView& f = sim.input.free_views[fi];
    size_t k = 0;
    while (sim.input.cameras[k].name != f.camera) ++k;
    FreeView got{f.camera, static_cast<int>(out.size()), {}};
    got.circles = detectFree(sim.input.cameras[k].intrinsics, target, scene,
                             sim.truth.T_cam_target_free[fi], ro, seed * 104729u + fi, truth);
    if (got.circles.empty()) {
      ++r.refused;
      continue;
    }
    out.push_back(got);
  }
  r.detection.add(truth);
}

Rendered renderSession(RodSimulation sim, const RenderOptions& ro, std::uint64_t seed) {
  const CircleGridTarget target(sim.input.target);
  const PlanarScene scene = sceneFromCircleGrid(target);
  Rendered r;
  Detected truth;
  for (const TargetView& v : sim.input.views) {
    const RodView where = rodView(sim, v);
    const CircleGridDetection d = renderAndDetectRodView(sim, target, scene, v, where, seed, ro);
    if (!d.found()) {
      ++r.refused;
      continue;
    }
    TargetView rv = v;
    rv.group = where.group;
    std::vector<Eigen::Vector2d> t;
    for (const auto& c : d.circles) {
      rv.circles.push_back({c.id, c.centre_px, c.centre_sigma_px, c.area_px});
      t.push_back(trueCentroid(sim.input.cameras[where.camera].intrinsics, where.T_cam_target,
                               target.circle(c.id)));
    }
    r.views.push_back(rv);
    truth.views.push_back(rv);
    truth.truth.push_back(t);
  }
  r.detection.add(truth);
  for (const auto& [tilt, per_camera, into] :
       {std::tuple<double, int, std::vector<FreeView>*>{40.0, 25, &r.free},
        {15.0, 15, &r.free_low}}) {
    RodSimulation s = sim;
    FreeViewSimOptions fo;
    fo.per_camera = per_camera;
    fo.tilt_max_deg = tilt;
    fo.seed = seed * 31u + static_cast<std::uint64_t>(tilt);
    simulateFreeViews(s, fo);
    renderFree(s, target, scene, ro, seed + static_cast<std::uint64_t>(tilt), *into, r);
  }
  return r;
}

// The first `n` free views of every camera, renumbered.
std::vector<FreeView> firstPerCamera(const std::vector<FreeView>& all, int n) {
  std::map<std::string, int> count;
  std::vector<FreeView> out;
  for (const FreeView& f : all)
    if (count[f.camera]++ < n) {
      out.push_back(f);
      out.back().index = static_cast<int>(out.size()) - 1;
    }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  SessionRunOptions run;
  int sessions = 30, supersample = 4;
  double noise_grey = 2.0, blur_px = 0.8;
  CommandLine cl;
  addSessionRunOptions(cl, run)
      .positional("sessions", sessions)
      .positional("noise_grey", noise_grey)
      .positional("blur_px", blur_px)
      .positional("supersample", supersample);
  if (!cl.parse(argc, argv)) return 2;
  std::printf(
      "# method R with free views: %d rendered sessions (5 placements), noise %.1f grey, blur "
      "%.1f px\n\n",
      sessions, noise_grey, blur_px);
  RenderOptions ro;
  ro.noise_sigma = noise_grey;
  ro.blur_sigma_px = blur_px;
  ro.supersample = supersample;
  std::map<std::string, PoseErrorAcc> acc;
  DetectionErrorSums det_all;
  int refused = 0;
  for (int trial = run.first; trial < run.first + sessions; ++trial) {
    RodSimOptions o;
    o.cameras = 2;
    o.placements = 5;
    o.seed = 7000 + static_cast<uint64_t>(trial);
    o.tilt_max_deg = 3;  // attitude-varied, as the tolerance study
    const RodSimulation sim = simulateRodRig(o);
    const Rendered r = renderSession(sim, ro, o.seed);
    det_all.add(r.detection);
    refused += r.refused;
    RodInput exact = sim.input;
    exact.views = r.views;
    RodInput stated = exact;
    std::mt19937_64 rng(o.seed * 31u);
    std::normal_distribution<double> N;
    for (auto& c : stated.cameras) drawIntrinsics(c.intrinsics, kRodIntrinsicsSigma, rng, N);
    stated.uncertainty.intrinsics.assign(stated.cameras.size(),
                                         diagonalCovariance(kRodIntrinsicsSigma));
    RodInput nominal = exact;
    for (auto& c : nominal.cameras) c.intrinsics = nominalIntrinsics(c.intrinsics, 0.02);

    std::vector<std::pair<std::string, RodInput>> rows;
    rows.emplace_back("a. exact inputs, no free views", exact);
    for (int n : {0, 5, 10, 15, 25}) {
      RodInput in = stated;
      in.free_views = firstPerCamera(r.free, n);
      char key[96];
      std::snprintf(key, sizeof key, "b. intrinsics off by their stated 1σ, %2d free views", n);
      rows.emplace_back(key, in);
    }
    RodInput low = stated;
    low.free_views = firstPerCamera(r.free_low, 15);
    rows.emplace_back("c. stated 1σ, 15 free views tilted 15° (not 40°)", low);
    for (int n : {10, 15, 25}) {
      RodInput in = nominal;
      in.free_views = firstPerCamera(r.free, n);
      char key[96];
      std::snprintf(key, sizeof key, "d. nominal intrinsics only, %2d free views", n);
      rows.emplace_back(key, in);
    }
    for (const auto& [key, in] : rows) {
      try {
        const RodSolution s = solveRodJoint(in);
        acc[key].add(sim.truth.T_base_cam[1], s.parameters.T_base_cam[1],
                     s.extrinsics.cameras[1].covariance);
        if (run.diag) {
          const PoseDifference d =
              poseDifference(sim.truth.T_base_cam[1], s.parameters.T_base_cam[1]);
          std::fprintf(stderr, "trial %d, %s: %.2f″ %.4f mm, σ0 %.4f px\n", trial, key.c_str(),
                       d.rotation_arcsec, d.translation_mm, s.extrinsics.sigma0_px);
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "trial %d, %s: %s\n", trial, key.c_str(), e.what());
      }
    }
    std::fprintf(stderr, "trial %d done\n", trial);
  }
  std::printf(
      "detection error vs true area centroid: %.4f px RMS per axis (detector's predicted σ: "
      "%.4f px); views in which the plate was not found: %d\n\n",
      det_all.errorRms(), det_all.predictedRms(), refused);
  printPoseErrorTable(acc);
  const PoseErrorAcc& ex = acc["a. exact inputs, no free views"];
  std::printf("\nerror / exact-input error (rotation, translation):\n\n");
  for (const auto& [k, a] : acc)
    std::printf("- %s: %.2f×, %.2f×\n", k.c_str(), a.rot() / ex.rot(), a.tr() / ex.tr());
  return 0;
}
