// Which placements make the intrinsics observable in method L (issue 12 step 5;
// docs/accuracy.md): synthetic sessions (true area centroids + Gaussian noise, the paper's rig,
// the bar placed by hand as LineFreePlacement places it) with the study's stated tolerances
// (study_line_tolerances: fx fy cx cy 1 px, k1 0.005, the bar's scale 1e-4), refined with their
// priors, for a grid of the bar's turn in the image and its tilt in depth. Prints, for camera 2,
// the error budget (RMS over seeds) and the spread of the bar's image direction in camera 2 that
// the operator guidance measures (largest angle between two placements' directions).
//
//   study_line_observability [seeds=3] [noise_px=0.005] [placements=12]
//                            [image_turns=2,8,20] [depth_tilts=2,10,25]
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"

#include "bench/support/command_line.hpp"
#include "bench/support/drawn_inputs.hpp"

using namespace spancal;
using namespace spancal::study;

namespace {

// Largest angle between the image directions of the bar's views in `camera` (degrees, ≤ 90).
double imageTurnSpreadDeg(const LineSolveInput& in, const std::string& camera) {
  std::vector<double> dirs;
  for (const auto& v : in.views) {
    if (v.camera != camera || v.circles.size() < 2) continue;
    const Eigen::Vector2d d = v.circles.back().centre_px - v.circles.front().centre_px;
    dirs.push_back(std::atan2(d.y(), d.x()));
  }
  double spread = 0;
  for (size_t i = 0; i < dirs.size(); ++i)
    for (size_t j = i + 1; j < dirs.size(); ++j) {
      double a = std::fmod(std::abs(dirs[i] - dirs[j]) * 180 / std::numbers::pi, 180.0);
      spread = std::max(spread, std::min(a, 180 - a));
    }
  return spread;
}

}  // namespace

int main(int argc, char** argv) {
  int seeds = 3, placements = 12;
  double noise = 0.005;
  std::vector<double> turns = {2, 8, 20}, tilts = {2, 10, 25};
  if (!CommandLine()
           .positional("seeds", seeds)
           .positional("noise_px", noise)
           .positional("placements", placements)
           .positional("image_turns", turns)
           .positional("depth_tilts", tilts)
           .parse(argc, argv))
    return 2;
  const IntrinsicsSigma& isig = kLineIntrinsicsSigma;
  std::printf(
      "# method L: error budget of camera 2 against the bar's turn in the image and tilt in depth "
      "(%d seeds, %.4f px noise, %d placements)\n\n"
      "| image turn ± (°) | image-direction spread, cam2 (°) | depth tilt ± (°) | noise part (″ / "
      "mm) | intrinsics part (″ / mm) | intrinsics / noise (translation) | fx 1σ after / prior | "
      "cx 1σ after / prior |\n|---|---|---|---|---|---|---|---|\n",
      seeds, noise, placements);
  for (double turn : turns)
    for (double tilt : tilts) {
      double n_r = 0, n_t = 0, i_r = 0, i_t = 0, fx = 0, cx = 0, spread = 0;
      int ok = 0;
      for (int seed = 0; seed < seeds; ++seed) {
        LineSimConfig cfg;
        cfg.seed = 9100 + static_cast<std::uint64_t>(seed);
        cfg.placements = placements;
        cfg.evaluation_placements = 0;
        cfg.noise_px = noise;
        cfg.centre = SimCentreModel::AreaCentroid;
        cfg.free.enabled = true;
        cfg.free.max_image_turn_deg = turn;
        cfg.free.max_depth_tilt_deg = tilt;
        try {
          LineSimSession sim = simulateLineSession(cfg);
          const IntrinsicsCovariance C = diagonalCovariance(isig);
          for (const auto& c : sim.input.cameras) sim.input.uncertainty.intrinsics[c.name] = C;
          sim.input.uncertainty.spacing_scale_sigma = kLineSpacingSigma;
          const LineSolveReport rep = solveLineDetailed(sim.input);
          const std::string cam2 = sim.input.cameras.at(1).name;
          const ErrorBudget* b = nullptr;
          for (const auto& x : rep.budget)
            if (x.camera == cam2) b = &x;
          if (!b) throw std::runtime_error("no budget for " + cam2);
          n_r += b->noise_arcsec * b->noise_arcsec, n_t += b->noise_mm * b->noise_mm;
          i_r += b->intrinsics_arcsec * b->intrinsics_arcsec;
          i_t += b->intrinsics_mm * b->intrinsics_mm;
          const IntrinsicsCovariance& K = rep.refined.intrinsics_covariance.at(cam2);
          fx += K(0, 0) / (isig[0] * isig[0]);
          cx += K(2, 2) / (isig[2] * isig[2]);
          const double s = imageTurnSpreadDeg(sim.input, cam2);
          spread += s * s;
          ++ok;
        } catch (const std::exception& e) {
          std::fprintf(stderr, "turn %.0f tilt %.0f seed %d: %s\n", turn, tilt, seed, e.what());
        }
      }
      if (!ok) continue;
      auto r = [&](double v) { return std::sqrt(v / ok); };
      std::printf("| %.0f | %.1f | %.0f | %.2f / %.4f | %.2f / %.4f | %.2f | %.2f | %.2f |\n", turn,
                  r(spread), tilt, r(n_r), r(n_t), r(i_r), r(i_t), r(i_t) / r(n_t), r(fx), r(cx));
      std::fflush(stdout);
    }
  return 0;
}
