// The rig check (calib/check/rig_check.hpp) on rendered method-R sessions: how often an
// unmoved rig is reported moved (false alarms) and the smallest movement of one camera that is
// detected 95 % of the time, per axis, with one and with three check placements.
//
//   study_check [--rigs 4] [--checks 50] [--cameras 3] [--noise 2] [--blur 0.7] [--seed 1]
//   study_check --intrinsics-off [--calibration-placements 8] [--cache DIR] [--move-arcsec 10]
//               [--move-mm 0.05] [--alpha 0.001] ...: after a calibration that refined the
//               intrinsics (refined_mode.hpp)
//
// Each rig (seeded) is rendered at 5 calibration placements and 3·checks further placements;
// the calibration's joint solution is the committed file, every block of 3 further placements is
// one 3-placement check, and each of its placements alone a 1-placement check. Images go through
// the real renderer and detector; σ per view is the detector's own predicted centre σ. A movement Δ
// of the last camera is applied to the committed file instead of re-rendering: a camera moved by Δ
// against an unchanged file and a file wrong by Δ⁻¹ against an unmoved camera give the same images,
// hence the same check. Prints Markdown for docs/accuracy.md.
#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "calib/check/chi_square.hpp"
#include "calib/check/rig_check.hpp"
#include "calib/core/residual_scale.hpp"
#include "calib/detect/circle_grid_detector.hpp"
#include "calib/optim/pose_refinement.hpp"
#include "calib/render/render.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/rod/rod_solver.hpp"

#include "bench/check/refined_mode.hpp"
#include "bench/support/command_line.hpp"
#include "bench/support/rig_check_study.hpp"
#include "bench/support/rod_views.hpp"

using namespace spancal;
using namespace spancal::study;

namespace {

struct Options : RigStudyOptions {
  Options() : RigStudyOptions{4, 50, 2, 0.7, 1} {}
  int cameras = 3;
};

struct RenderedRig {
  RodSimulation sim;
  std::vector<double> sigma;  // per view of sim.input.views
  double det_ss = 0, sigma_ss = 0;
  int det_n = 0;
};

RenderedRig renderRig(const Options& o, int r) {
  RodSimOptions so;
  so.cameras = o.cameras;
  so.placements = 5 + 3 * o.checks;
  so.seed = o.seed * 1000 + static_cast<unsigned long>(r);
  RenderedRig out;
  out.sim = simulateRodRig(so);
  RodSimulation& sim = out.sim;
  const CircleGridTarget target(sim.input.target);
  const PlanarScene scene = sceneFromCircleGrid(target);
  std::vector<TargetView> views;
  RenderOptions ro;
  ro.noise_sigma = o.noise;
  ro.blur_sigma_px = o.blur;
  for (const TargetView& v : sim.input.views) {
    const RodView where = rodView(sim, v);
    const auto& K = sim.input.cameras[where.camera].intrinsics;
    const CircleGridDetection d = renderAndDetectRodView(sim, target, scene, v, where, so.seed, ro);
    if (!d.found()) continue;
    TargetView rv = v;
    rv.group = where.group;
    double s2 = 0;
    for (const auto& c : d.circles) {
      rv.circles.push_back({c.id, c.centre_px});
      s2 += c.centre_sigma_px * c.centre_sigma_px;
      const Eigen::Vector2d truth = predictCircleCentre(K, target.circle(c.id), where.T_cam_target,
                                                        CentreModel::AreaCentroid);
      out.det_ss += (c.centre_px - truth).squaredNorm();
      out.det_n += 2;
    }
    out.sigma_ss += s2 * 2;
    out.sigma.push_back(std::sqrt(s2 / static_cast<double>(d.circles.size())));
    views.push_back(rv);
  }
  sim.input.views = views;
  return out;
}

RodInput subset(const RodInput& in, const std::vector<double>& sigma, int first, int count,
                std::vector<double>& sigma_out) {
  RodInput s = in;
  s.views.clear();
  sigma_out.clear();
  for (size_t i = 0; i < in.views.size(); ++i)
    if (in.views[i].placement >= first && in.views[i].placement < first + count) {
      s.views.push_back(in.views[i]);
      sigma_out.push_back(sigma[i]);
    }
  return s;
}

struct Tally : VerdictTally {
  std::vector<double> d2;         // every non-base camera's Mahalanobis² (χ²(6) if honest)
  std::vector<double> fit_ratio;  // every camera's (σ_check/σ_committed)², F(ν, ν_ref) if honest
  std::vector<double> fit_tail;  // its F cdf: uniform on (0, 1) if honest
  int fit_tests = 0;             // camera fit tests
  double ratio_det_sum = 0;      // (σ_check / detector σ)²
  MovementDetections detected;   // of the moved camera
};

// Movements searched: up to 100″ and 1 mm.
std::vector<double> grid(int axis) { return movementGrid(axis, 100, 1); }

}  // namespace

int main(int argc, char** argv) {
  Options o;
  RefinedStudyOptions ref;
  bool intrinsics_off = false;
  CommandLine cl;
  addRigStudyOptions(cl, o)
      .option("--cameras", o.cameras)
      .flag("--intrinsics-off", intrinsics_off)
      .option("--calibration-placements", ref.calibration_placements)
      .option("--cache", ref.cache)
      .option("--move-arcsec", ref.move_arcsec)
      .option("--move-mm", ref.move_mm)
      .option("--alpha", ref.alpha);
  if (!cl.parse(argc, argv)) return 2;
  if (o.rigs < 1 || o.checks < 1 || o.cameras < 2 || ref.calibration_placements < 2) {
    std::fprintf(stderr,
                 "need --rigs >= 1, --checks >= 1, --cameras >= 2, --calibration-placements >= "
                 "2\n");
    return 2;
  }
  if (intrinsics_off) {
    static_cast<RigStudyOptions&>(ref) = o;
    ref.cameras = o.cameras;
    return runRefinedStudy(ref);
  }
  // Every check is judged at each false-alarm rate of the sweep (the fit is the same): the
  // tests' tails decide which nominal rate gives the measured rate wanted (docs/check.md).
  const std::vector<double> alphas = {0.01, 0.005, 0.002, 0.001, 0.0005};
  RigCheckOptions opt;
  std::map<std::pair<double, int>, Tally> tallies;  // by (false-alarm rate, check placements)
  double det_ss = 0, sigma_ss = 0, sigma0_ss = 0;
  int det_n = 0, sigma0_n = 0;
  try {
    for (int r = 0; r < o.rigs; ++r) {
      const RenderedRig rig = renderRig(o, r);
      det_ss += rig.det_ss;
      sigma_ss += rig.sigma_ss;
      det_n += rig.det_n;
      std::vector<double> s;
      const RodInput calib = subset(rig.sim.input, rig.sigma, 0, 5, s);
      RodSolution committed = solveRodJoint(calib);
      // What writing extrinsics.json adds: each camera's own residual scale.
      setCameraResidualScales(committed.extrinsics);
      sigma0_ss += committed.extrinsics.sigma0_px * committed.extrinsics.sigma0_px;
      ++sigma0_n;
      const size_t k = static_cast<size_t>(o.cameras - 1);
      for (int c = 0; c < o.checks; ++c) {
        // One 3-placement check, and each of its placements alone as a 1-placement check.
        const int first = 5 + 3 * c;
        for (const auto& [from, P] : {std::pair{first, 3}, std::pair{first, 1},
                                      std::pair{first + 1, 1}, std::pair{first + 2, 1}}) {
          const RodInput check = subset(rig.sim.input, rig.sigma, from, P, s);
          const RodCheckFit fit = fitRodCheck(check, s, committed.extrinsics.base_camera, opt);
          for (const double alpha : alphas) {
            opt.false_alarm_rate = alpha;
            Tally& t = tallies[{alpha, P}];
            const RigCheck unmoved = judgeRodCheck(fit, committed.extrinsics, opt);
            t.add(unmoved.verdict);
            for (const auto& cc : unmoved.cameras) {
              if (cc.change_determined) t.d2.push_back(cc.mahalanobis * cc.mahalanobis);
              if (!cc.fit_tested) continue;
              ++t.fit_tests;
              t.fit_ratio.push_back(cc.fit_ratio);
              t.fit_tail.push_back(fisherCdf(cc.fit_ratio, cc.fit_dof, cc.fit_reference_dof));
              t.ratio_det_sum += std::pow(cc.fit_sigma_px / cc.detector_sigma_px, 2);
            }
            // The moved camera's verdict against a moved committed file is "moved" exactly when
            // its Mahalanobis distance to the free fit exceeds the limit (judgeRodCheck; the
            // covariances do not depend on the committed pose), computed here directly: judging
            // the whole check again per grid point cost 90 % of the run.
            const CameraCheck& ck = unmoved.cameras[k];
            if (!ck.change_determined) continue;
            size_t in_k = 0;
            while (fit.input.cameras[in_k].name != ck.camera) ++in_k;
            const Pose& T_free = fit.free.extrinsics.cameras[in_k].T_base_cam;
            const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(ck.change_covariance);
            for (int a = 0; a < kMovementAxes; ++a) {
              const auto g = grid(a);
              for (size_t m = 0; m < g.size(); ++m) {
                const Pose T_moved =
                    movedAlongAxis(committed.extrinsics.cameras[k].T_base_cam, a, g[m]);
                const Eigen::AngleAxisd aa(T_free.rotation() * T_moved.rotation().transpose());
                Eigen::Matrix<double, 6, 1> d;
                d << aa.axis() * aa.angle(), T_free.translation() - T_moved.translation();
                t.detected.add(a, m, std::sqrt(d.dot(ldlt.solve(d))) > ck.mahalanobis_limit);
              }
            }
          }
        }
      }
      std::fprintf(stderr, "rig %d of %d done\n", r + 1, o.rigs);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "study_check: %s\n", e.what());
    return 1;
  }

  std::printf(
      "# Rig check on rendered method-R sessions: %d rigs × %d blocks of 3 placements, %d cameras, "
      "noise %.1f grey, blur %.2f px\n\n",
      o.rigs, o.checks, o.cameras, o.noise, o.blur);
  std::printf(
      "detection error vs true centroid %.4f px RMS per axis; detector's predicted σ %.4f px; "
      "calibration σ0 %.4f px (RMS over rigs)\n\n",
      std::sqrt(det_ss / det_n), std::sqrt(sigma_ss / det_n), std::sqrt(sigma0_ss / sigma0_n));
  printFalseAlarmHeader("check placements");
  for (const auto& [key, t] : tallies) printFalseAlarmRow(key.first, key.second, t);
  std::printf(
      "\nChange test (any α): d² is χ²(6) if both covariances are honest\n\n"
      "| check placements | non-base cameras | mean d² (6) | d² above χ²₆ 99 %% (1 %%) | above "
      "99.9 %% (0.1 %%) |\n|---|---|---|---|---|\n");
  const double q99 = chiSquareQuantile(0.99, 6), q999 = chiSquareQuantile(0.999, 6);
  for (const auto& [key, t] : tallies) {
    if (key.first != alphas.front()) continue;
    double sum = 0;
    int above = 0, above3 = 0;
    for (double d : t.d2) {
      sum += d;
      above += d > q99;
      above3 += d > q999;
    }
    const double n = static_cast<double>(t.d2.size());
    std::printf("| %d | %zu | %.2f | %.2f %% | %.2f %% |\n", key.second, t.d2.size(), sum / n,
                100.0 * above / n, 100.0 * above3 / n);
  }
  std::printf(
      "\nFit test per camera (any α): the ratio (σ_check/σ_committed)² is F(ν, ν_ref) if the "
      "reference is honest (mean ≈ 1, F cdf uniform)\n\n"
      "| check placements | camera tests | mean ratio | F cdf > 0.9 (10 %%) | F cdf > 0.99 (1 %%) "
      "| "
      "F cdf > 0.999 (0.1 %%) | mean (σ_check/detector σ)² |\n|---|---|---|---|---|---|---|\n");
  for (const auto& [key, t] : tallies) {
    if (key.first != alphas.front()) continue;
    double sum = 0;
    int above90 = 0, above99 = 0, above999 = 0;
    for (size_t i = 0; i < t.fit_ratio.size(); ++i) {
      sum += t.fit_ratio[i];
      above90 += t.fit_tail[i] > 0.9;
      above99 += t.fit_tail[i] > 0.99;
      above999 += t.fit_tail[i] > 0.999;
    }
    const double n = std::max<double>(1, static_cast<double>(t.fit_ratio.size()));
    std::printf("| %d | %d | %.3f | %.1f %% | %.2f %% | %.2f %% | %.3f |\n", key.second,
                t.fit_tests, sum / n, 100.0 * above90 / n, 100.0 * above99 / n,
                100.0 * above999 / n, t.ratio_det_sum / n);
  }
  std::printf(
      "\nSmallest movement of camera %d (the last) detected in ≥ 95 %% of the checks (grid step "
      "×1.2), by α set:\n\n| axis |",
      o.cameras);
  for (const double alpha : alphas) std::printf(" 1 pl., α %.4g | 3 pl., α %.4g |", alpha, alpha);
  std::printf("\n|---|");
  for (size_t i = 0; i < 2 * alphas.size(); ++i) std::printf("---|");
  std::printf("\n");
  for (int a = 0; a < kMovementAxes; ++a) {
    std::printf("| %s |", kAxisName[a]);
    for (const double alpha : alphas)
      for (int P : {1, 3}) {
        const Tally& t = tallies[{alpha, P}];
        printSmallestDetectedCell(a, t.detected.smallestDetected(a, grid(a), t.checks));
      }
    std::printf("\n");
  }
  return 0;
}
