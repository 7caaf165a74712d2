// Which placements make the intrinsics observable in method R (issue 12 step 5;
// docs/accuracy.md): synthetic sessions (true area centroids + Gaussian noise, the paper's rig,
// 2 cameras) with the study's stated input tolerances, for a grid of attitude spreads (roll
// about the rod, tilt of the rod) and placement counts. Prints, for camera 2, the error budget
// of the joint adjustment with the priors (RMS over seeds): the detection-noise part, the
// intrinsics part and how far the 1σ of the intrinsics shrank below their prior.
//
//   study_rod_observability [seeds=3] [noise_px=0.005] [rolls=0,25] [tilts=1,3,10,20]
//                           [placements=5,10,20,40]
// The "roll spread" column is what the operator guidance measures (guidance::rollSpreadDeg:
// the largest minus the smallest turn about the rod), RMS over the seeds.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "calib/guidance/guidance.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/rod/rod_solver.hpp"

#include "bench/support/command_line.hpp"
#include "bench/support/drawn_inputs.hpp"

using namespace spancal;
using namespace spancal::study;

int main(int argc, char** argv) {
  int seeds = 3;
  double noise = 0.005;
  std::vector<double> rolls = {0, 25}, tilts = {1, 3, 10, 20}, counts = {5, 10, 20, 40};
  if (!CommandLine()
           .positional("seeds", seeds)
           .positional("noise_px", noise)
           .positional("rolls", rolls)
           .positional("tilts", tilts)
           .positional("placements", counts)
           .parse(argc, argv))
    return 2;
  const IntrinsicsSigma& isig = kRodIntrinsicsSigma;
  std::printf(
      "# method R: error budget of camera 2 against attitude spread and placements (%d seeds, "
      "%.4f px noise)\n\n",
      seeds, noise);
  std::printf(
      "| roll ± (°) | roll spread (°) | tilt ± (°) | placements | noise part (″ / mm) | intrinsics "
      "part (″ / mm) | "
      "intrinsics / noise (translation) | rod + plate part (mm) | fx 1σ after / prior | cx 1σ "
      "after / prior |\n|---|---|---|---|---|---|---|---|---|---|\n");
  for (double roll : rolls)
    for (double tilt : tilts)
      for (double count : counts) {
        const int placements = static_cast<int>(count);
        double n_r = 0, n_t = 0, i_r = 0, i_t = 0, o_t = 0, fx = 0, cx = 0, spread = 0;
        int ok = 0;
        for (int seed = 0; seed < seeds; ++seed) {
          RodSimOptions o;
          o.placements = placements;
          o.seed = 100 + static_cast<uint64_t>(seed);
          o.roll_max_deg = roll;
          o.tilt_max_deg = tilt;
          try {
            RodSimulation sim = simulateRodRig(o);
            std::vector<Eigen::Matrix3d> attitudes;
            for (const auto& [p, T] : sim.truth.T_base_rod) attitudes.push_back(T.linear());
            const double sp = guidance::rollSpreadDeg(attitudes, Eigen::Vector3d::UnitX());
            simulateRodObservations(sim.input, sim.truth, CentreModel::AreaCentroid, noise,
                                    o.seed * 13 + 1);
            sim.input.uncertainty.intrinsics.assign(2, diagonalCovariance(isig));
            sim.input.uncertainty.group_offset_sigma_mm = {0, kRodOffsetSigmaMm};
            sim.input.uncertainty.plate_scale_sigma = kRodPlateScaleSigma;
            const RodSolution s = solveRodJoint(sim.input);
            const ErrorBudget& b = s.budget.at(0);
            n_r += b.noise_arcsec * b.noise_arcsec, n_t += b.noise_mm * b.noise_mm;
            i_r += b.intrinsics_arcsec * b.intrinsics_arcsec;
            i_t += b.intrinsics_mm * b.intrinsics_mm;
            o_t += b.rod_mm * b.rod_mm + b.target_mm * b.target_mm;
            const IntrinsicsCovariance& K = s.extrinsics.cameras[1].intrinsics_covariance;
            fx += K(0, 0) / (isig[0] * isig[0]);
            cx += K(2, 2) / (isig[2] * isig[2]);
            spread += sp * sp;
            ++ok;
          } catch (const std::exception& e) {
            std::fprintf(stderr, "roll %.0f tilt %.0f, %d placements, seed %d: %s\n", roll, tilt,
                         placements, seed, e.what());
          }
        }
        if (!ok) continue;
        auto r = [&](double v) { return std::sqrt(v / ok); };
        std::printf(
            "| %.0f | %.1f | %.0f | %d | %.2f / %.4f | %.2f / %.4f | %.2f | %.4f | %.2f | %.2f |\n",
            roll, r(spread), tilt, placements, r(n_r), r(n_t), r(i_r), r(i_t), r(i_t) / r(n_t),
            r(o_t), r(fx), r(cx));
        std::fflush(stdout);
      }
  return 0;
}
