#include "bench/check/refined_mode.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <vector>

#include "calib/check/check_inputs.hpp"
#include "calib/check/chi_square.hpp"
#include "calib/check/rig_check.hpp"
#include "calib/render/render.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/rod/rod_solver.hpp"

#include "bench/support/drawn_inputs.hpp"
#include "bench/support/rod_views.hpp"

namespace spancal::study {

namespace {

// The rig's detections, from the cache when it has them.
Detected detectRig(const RodSimulation& sim, uint64_t seed, const RefinedStudyOptions& o,
                   const SessionCache& cache, int rig) {
  Detected out;
  if (cache.read(rig, out)) return out;
  const CircleGridTarget target(sim.input.target);
  const PlanarScene scene = sceneFromCircleGrid(target);
  RenderOptions ro;
  ro.noise_sigma = o.noise;
  ro.blur_sigma_px = o.blur;
  for (const TargetView& v : sim.input.views) {
    const RodView where = rodView(sim, v);
    const CircleGridDetection d = renderAndDetectRodView(sim, target, scene, v, where, seed, ro);
    if (!d.found()) continue;
    TargetView rv = v;
    rv.group = where.group;
    std::vector<Eigen::Vector2d> truth;
    for (const auto& c : d.circles) {
      rv.circles.push_back({c.id, c.centre_px, c.centre_sigma_px, c.area_px});
      truth.push_back(trueCentroid(sim.input.cameras[where.camera].intrinsics, where.T_cam_target,
                                   target.circle(c.id)));
    }
    out.views.push_back(rv);
    out.truth.push_back(truth);
  }
  cache.write(rig, out);
  return out;
}

// The views of placements [first, first + count) and the detector's σ of each.
RodInput subset(const RodInput& in, int first, int count, std::vector<double>& sigma) {
  RodInput s = in;
  s.views.clear();
  sigma.clear();
  for (const auto& v : in.views)
    if (v.placement >= first && v.placement < first + count) {
      s.views.push_back(v);
      double s2 = 0;
      for (const auto& c : v.circles) s2 += c.sigma_px * c.sigma_px;
      sigma.push_back(std::sqrt(s2 / static_cast<double>(v.circles.size())));
    }
  return s;
}

// One way of checking: which calibration, which intrinsics the check holds, which committed
// covariance it tests against.
struct Way {
  const char* name;
  bool refined_calibration;  // false: exact intrinsics, no tolerances
  bool committed_models;     // false: the rig's own files held (before issue 19)
  bool conditional;          // false: the committed marginal covariance (before issue 19)
};
const Way kWays[] = {
    {"exact intrinsics, no tolerances (unchanged)", false, true, true},
    {"refined; the rig's files held, marginal covariance (before)", true, false, false},
    {"refined; committed models held, marginal covariance", true, true, false},
    {"refined; committed models held, covariance given the intrinsics (now)", true, true, true},
};

struct Tally : VerdictTally {
  std::vector<double> d2;
  int named = 0, moved_checks = 0;  // the moved camera named alone, of the checks that judged it
  int noted = 0;                    // checks whose notes named a differing intrinsics file
  MovementDetections detected;
};

std::vector<double> grid(int axis) { return movementGrid(axis, 100, 1); }

// Judges one fit both unmoved and with the last camera moved in the committed file.
void judge(const RodCheckFit& fit, const ExtrinsicsSolution& committed, const RigCheckOptions& opt,
           const RefinedStudyOptions& o, Tally& t) {
  const RigCheck unmoved = judgeRodCheck(fit, committed, opt);
  t.add(unmoved.verdict);
  for (const auto& cc : unmoved.cameras)
    if (cc.change_determined) t.d2.push_back(cc.mahalanobis * cc.mahalanobis);
  const size_t k = committed.cameras.size() - 1;
  const CameraCheck& ck = unmoved.cameras[k];
  if (!ck.change_determined) return;
  // A move of Δ applied to the committed file gives the check of a camera moved by Δ⁻¹
  // (study_check.cpp): named when it alone is reported moved.
  ExtrinsicsSolution moved = committed;
  Pose& T = moved.cameras[k].T_base_cam;
  T = movedAlongAxis(movedAlongAxis(T, 1, o.move_arcsec), 3, o.move_mm);
  const RigCheck m = judgeRodCheck(fit, moved, opt);
  int others = 0;
  for (size_t c = 0; c + 1 < m.cameras.size(); ++c)
    others += m.cameras[c].verdict != CheckVerdict::Holds;
  ++t.moved_checks;
  t.named += m.cameras[k].verdict == CheckVerdict::Moved && others == 0 &&
             m.summary.find(ck.camera + " moved") != std::string::npos;
  // The smallest move detected per axis: d against the moved pose, directly (the covariances do
  // not depend on the committed pose).
  size_t in_k = 0;
  while (fit.input.cameras[in_k].name != ck.camera) ++in_k;
  const Pose& T_free = fit.free.extrinsics.cameras[in_k].T_base_cam;
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(ck.change_covariance);
  for (int a = 0; a < kMovementAxes; ++a) {
    const auto g = grid(a);
    for (size_t i = 0; i < g.size(); ++i) {
      const Pose Tm = movedAlongAxis(committed.cameras[k].T_base_cam, a, g[i]);
      const Eigen::AngleAxisd aa(T_free.rotation() * Tm.rotation().transpose());
      Eigen::Matrix<double, 6, 1> d;
      d << aa.axis() * aa.angle(), T_free.translation() - Tm.translation();
      t.detected.add(a, i, std::sqrt(d.dot(ldlt.solve(d))) > ck.mahalanobis_limit);
    }
  }
}

ExtrinsicsSolution withoutConditional(ExtrinsicsSolution s) {
  for (auto& c : s.cameras) c.has_covariance_given_intrinsics = false;
  return s;
}

void printTables(const RefinedStudyOptions& o, const std::map<int, Tally>& tallies) {
  const double q99 = chiSquareQuantile(0.99, 6);
  std::printf(
      "| calibration; what the check holds and tests against | checks | reported moved | does "
      "not fit | false alarms | cannot tell | mean d² (χ²₆: 6) | d² > χ²₆ 99 %% (1 %%) | moved "
      "camera named (%.0f″ about y + %.3f mm along x) | files reported differing |\n"
      "|---|---|---|---|---|---|---|---|---|---|\n",
      o.move_arcsec, o.move_mm);
  for (const auto& [w, t] : tallies) {
    double sum = 0;
    int above = 0;
    for (double d : t.d2) sum += d, above += d > q99;
    const double n = static_cast<double>(std::max<size_t>(1, t.d2.size()));
    const int either = t.moved + t.misfits;
    std::printf("| %s | %d | %d | %d | %d (%.2f %%) | %d | %.2f | %.2f %% | %d of %d | %d |\n",
                kWays[w].name, t.checks, t.moved, t.misfits, either, 100.0 * either / t.checks,
                t.cannot_tell, sum / n, 100.0 * above / n, t.named, t.moved_checks, t.noted);
  }
  std::printf(
      "\nSmallest movement of the last camera detected in ≥ 95 %% of the checks (grid ×1.2):\n\n"
      "| calibration; what the check holds and tests against |");
  for (int a = 0; a < kMovementAxes; ++a) std::printf(" %s |", kAxisName[a]);
  std::printf("\n|---|");
  for (int a = 0; a < kMovementAxes; ++a) std::printf("---|");
  std::printf("\n");
  for (const auto& [w, t] : tallies) {
    std::printf("| %s |", kWays[w].name);
    for (int a = 0; a < kMovementAxes; ++a)
      printSmallestDetectedCell(a, t.detected.smallestDetected(a, grid(a), t.moved_checks));
    std::printf("\n");
  }
}

}  // namespace

int runRefinedStudy(const RefinedStudyOptions& o) {
  const SessionCache cache(o.cache, true);
  RigCheckOptions opt;
  opt.false_alarm_rate = o.alpha;
  std::map<int, Tally> tallies;
  DetectionErrorSums det;
  double shift_ss = 0;
  int shift_n = 0;
  std::string example_note;
  try {
    for (int r = 0; r < o.rigs; ++r) {
      RodSimOptions so;
      so.cameras = o.cameras;
      so.placements = o.calibration_placements + o.checks;
      so.seed = o.seed * 1000 + static_cast<unsigned long>(r);
      so.tilt_max_deg = 3;  // attitude-varied, as the tolerance studies: intrinsics observable
      RodSimulation sim = simulateRodRig(so);
      const Detected d = detectRig(sim, so.seed, o, cache, r);
      det.add(d);
      sim.input.views = d.views;
      // The rig's intrinsics files: the truth off by draws of their stated 1σ.
      std::mt19937_64 rng(so.seed * 31u);
      std::normal_distribution<double> N;
      RodInput files = sim.input;
      for (auto& c : files.cameras) drawIntrinsics(c.intrinsics, kRodIntrinsicsSigma, rng, N);
      files.uncertainty.intrinsics.assign(files.cameras.size(),
                                          diagonalCovariance(kRodIntrinsicsSigma));
      std::vector<double> sigma;
      const ExtrinsicsSolution exact =
          solveRodJoint(subset(sim.input, 0, o.calibration_placements, sigma)).extrinsics;
      const ExtrinsicsSolution refined =
          solveRodJoint(subset(files, 0, o.calibration_placements, sigma)).extrinsics;
      for (const auto& c : refined.cameras)
        for (size_t i = 0; i < 10; ++i)
          if (kRodIntrinsicsSigma[i] > 0)
            shift_ss += c.intrinsics_shift_sigma[i] * c.intrinsics_shift_sigma[i], ++shift_n;
      files.uncertainty = {};  // a check states no tolerances
      for (int c = 0; c < o.checks; ++c) {
        const int p = o.calibration_placements + c;
        for (int w = 0; w < static_cast<int>(std::size(kWays)); ++w) {
          const Way& way = kWays[w];
          const ExtrinsicsSolution& committed = way.refined_calibration ? refined : exact;
          RodInput check = subset(way.refined_calibration ? files : sim.input, p, 1, sigma);
          Tally& t = tallies[w];
          if (way.committed_models) {
            const CheckIntrinsics ci = checkIntrinsics(check.cameras, committed);
            check.cameras = ci.cameras;
            t.noted += !ci.notes.empty();
            if (!ci.notes.empty() && example_note.empty()) example_note = ci.notes.front();
          }
          const RodCheckFit fit = fitRodCheck(check, sigma, committed.base_camera, opt);
          judge(fit, way.conditional ? committed : withoutConditional(committed), opt, o, t);
        }
      }
      std::fprintf(stderr, "rig %d of %d done\n", r + 1, o.rigs);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "study_check --intrinsics-off: %s\n", e.what());
    return 1;
  }
  std::printf(
      "# Rig check after a calibration that refined the intrinsics: %d rendered rigs × %d "
      "one-placement checks, %d cameras, %d calibration placements (tilts to 3°), noise %.1f "
      "grey, blur %.2f px, α %.4g\n\n",
      o.rigs, o.checks, o.cameras, o.calibration_placements, o.noise, o.blur, o.alpha);
  std::printf(
      "detection error vs true centroid %.4f px RMS per axis (detector's predicted σ %.4f px); "
      "the refined calibration's intrinsics moved %.2f prior σ RMS from the files\n\n",
      det.errorRms(), det.predictedRms(), std::sqrt(shift_ss / std::max(1, shift_n)));
  printTables(o, tallies);
  std::printf("\nThe note of the first check with the rig's files: \"%s\"\n", example_note.c_str());
  return 0;
}

}  // namespace spancal::study
