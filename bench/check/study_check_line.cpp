// The method-L rig check (calib/check/line_check.hpp) on rendered bar sessions: how often an
// unmoved rig is reported moved or misfit (false alarms), and the smallest movement of one camera
// detected 95 % of the time, per axis, with one and with three bar placements per camera pair.
//
//   study_check_line [--rigs 4] [--checks 30] [--calibration 20] [--noise 1] [--blur 0.7]
//                    [--seed 1] [--threads 2] [--dump FILE]
//
// Each rig (seeded) is the paper's with a third camera (line_simulation.hpp, paperRig(true)):
// `calibration` placements alternating cam1–cam2 and cam1–cam3 are the committed calibration
// (solveLine, joint), then blocks of 6 further placements (3 per pair): each block is one
// 3-per-pair check, and its 3 pairs of placements each a 1-per-pair check. Every view is
// rendered (calib/render) and detected (line_detector.hpp). A movement Δ of the last camera is
// applied to the committed file: its distance is (δ − Δ)ᵀ W (δ − Δ) with the unmoved check's
// change δ and weight W (rig_check.hpp's change_weight), the check linearised at the committed
// pose. Prints Markdown for docs/accuracy.md, with the mean CPU time of one checkLineRig call
// (its thread's, the renders excluded: robust to a loaded machine). `--dump FILE`: every camera of
// every check at α = 0.001, one line each (verdict, d², its dof, fit ratio, RMS), to compare two
// builds check by check.
#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "calib/check/chi_square.hpp"
#include "calib/check/line_check.hpp"
#include "calib/core/error.hpp"
#include "calib/core/residual_scale.hpp"
#include "calib/line/line_bundle.hpp"
#include "calib/line/line_detector.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"

#include "bench/support/command_line.hpp"
#include "bench/support/rig_check_study.hpp"

using namespace spancal;
using namespace spancal::study;

namespace {

double threadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct Options : RigStudyOptions {
  Options() : RigStudyOptions{4, 30, 1, 0.7, 1} {}
  int calibration = 20, threads = 2;
  std::string dump;
};

struct RenderedRig {
  LineSimSession sim;             // input.views: the detections
  double det_ss = 0, sig_ss = 0;  // detection error² against the true centroids, predicted σ²
  int det_n = 0, refused = 0;
};

RenderedRig renderRig(const Options& o, int r) {
  LineSimConfig c;
  c.cameras = paperRig(true);
  c.target.camera_ranges["cam3"] = c.target.camera_ranges.at("cam2");
  c.placements = o.calibration + 6 * o.checks;
  c.evaluation_placements = 0;
  c.noise_px = 0;  // the true centroids; the images carry the noise
  c.seed = o.seed * 1000 + static_cast<unsigned long>(r);
  c.render_options.noise_sigma = o.noise;
  c.render_options.blur_sigma_px = o.blur;
  RenderedRig out;
  out.sim = simulateLineSession(c);
  const BarTarget target(c.target);
  const std::vector<TargetView> truth = out.sim.input.views;
  std::vector<TargetView> detected(truth.size());
  std::vector<char> found(truth.size(), 0);
  std::atomic<size_t> next{0};
  std::mutex m;
  auto work = [&] {
    for (size_t i; (i = next++) < truth.size();) {
      const TargetView& v = truth[i];
      size_t cam = 0;
      while (out.sim.truth[cam].name != v.camera) ++cam;
      const LineSimPlacement& pl = out.sim.placements[static_cast<size_t>(v.placement)];
      RenderOptions ro = c.render_options;
      ro.seed = c.seed * 7919 + static_cast<std::uint64_t>(v.placement) * 31 + cam;
      const cv::Mat image = renderBarImage(target, out.sim.truth[cam], pl, ro, c.clutter_discs,
                                           c.seed + static_cast<std::uint64_t>(v.placement));
      try {
        const LineDetection d =
            detectBar(image, target, out.sim.truth[cam].intrinsics, v.camera, v.placement);
        std::lock_guard lock(m);
        detected[i] = d.view;
        found[i] = 1;
        std::map<int, Eigen::Vector2d> t;
        for (const auto& p : v.circles) t[p.id] = p.centre_px;
        for (const auto& p : d.view.circles)
          if (t.count(p.id)) {
            out.det_ss += (p.centre_px - t[p.id]).squaredNorm();
            out.sig_ss += 2 * p.sigma_px * p.sigma_px;
            out.det_n += 2;
          }
      } catch (const SolveError&) {
        std::lock_guard lock(m);
        ++out.refused;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, o.threads); ++t) pool.emplace_back(work);
  for (auto& t : pool) t.join();
  out.sim.input.views.clear();
  for (size_t i = 0; i < truth.size(); ++i)
    if (found[i]) out.sim.input.views.push_back(detected[i]);
  return out;
}

LineSolveInput subset(const LineSolveInput& in, const std::vector<int>& placements) {
  LineSolveInput s = in;
  s.views.clear();
  for (const auto& v : in.views)
    if (std::find(placements.begin(), placements.end(), v.placement) != placements.end())
      s.views.push_back(v);
  return s;
}

struct Stats {
  std::vector<double> d2_tail;   // χ²(r) cdf of every judged camera's d²: uniform if honest
  std::vector<double> d2, rank;  // d² and its dof
  std::vector<double> fit_ratio, fit_tail;
  std::map<int, int> ranks;     // change_dof -> cameras
  MovementDetections detected;  // of the moved camera, in `judged` checks
  int judged = 0;
  std::map<int, std::vector<std::pair<double, double>>> linearity;  // axis -> (linear, full) d
};

// Movements searched: up to 2000″ and 20 mm (method L's checks see less than method R's).
std::vector<double> grid(int axis) { return movementGrid(axis, 2000, 20); }

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CommandLine cl;
  addRigStudyOptions(cl, o)
      .option("--calibration", o.calibration)
      .option("--threads", o.threads)
      .option("--dump", o.dump);
  if (!cl.parse(argc, argv)) return 2;
  if (o.rigs < 1 || o.checks < 1 || o.calibration < 4 || o.calibration % 2) {
    std::fprintf(stderr, "need --rigs >= 1, --checks >= 1, an even --calibration >= 4\n");
    return 2;
  }
  const std::vector<double> alphas = {0.01, 0.005, 0.002, 0.001, 0.0005};
  std::map<std::pair<double, int>, VerdictTally> tallies;  // by (α, placements per pair)
  std::map<int, Stats> stats;                              // by placements per pair, at α = 0.001
  double det_ss = 0, sig_ss = 0, sigma0_ss = 0, rot_ss = 0, tr_ss = 0;
  int det_n = 0, refused = 0, views = 0, rigs_done = 0;
  const std::string moved_cam = "cam3";
  std::map<int, std::pair<double, int>> check_time;  // per pair -> (seconds, checks)
  FILE* dump = o.dump.empty() ? nullptr : std::fopen(o.dump.c_str(), "w");
  if (!o.dump.empty() && !dump) {
    std::fprintf(stderr, "study_check_line: cannot write %s\n", o.dump.c_str());
    return 2;
  }
  std::map<std::string, double> truth_ss[2], truth_n[2], ref_ss;
  try {
    for (int r = 0; r < o.rigs; ++r) {
      const RenderedRig rig = renderRig(o, r);
      det_ss += rig.det_ss, sig_ss += rig.sig_ss, det_n += rig.det_n, refused += rig.refused;
      views += static_cast<int>(rig.sim.input.views.size()) + rig.refused;
      std::vector<int> calib;
      for (int p = 0; p < o.calibration; ++p) calib.push_back(p);
      LineSolveOptions so;
      so.base_camera = "cam1";
      ExtrinsicsSolution committed = solveLine(subset(rig.sim.input, calib), so);
      setCameraResidualScales(committed);  // as extrinsics.json carries it
      sigma0_ss += committed.sigma0_px * committed.sigma0_px;
      for (const auto& c : committed.cameras)
        if (c.camera != "cam1") {
          rot_ss += c.covariance.topLeftCorner<3, 3>().trace();
          tr_ss += c.covariance.bottomRightCorner<3, 3>().trace();
        }
      ++rigs_done;
      {  // the detection error at the truth, calibration views against check views
        const BarTarget target(rig.sim.input.target);
        for (const auto& v : rig.sim.input.views) {
          size_t cam = 0;
          while (rig.sim.truth[cam].name != v.camera) ++cam;
          const auto res = lineViewResiduals(
              target, rig.sim.truth[cam].intrinsics, rig.sim.truth[cam].T_base_cam,
              rig.sim.placements[static_cast<size_t>(v.placement)].truth, v);
          const int k = v.placement < o.calibration ? 0 : 1;
          for (const auto& e : res)
            truth_ss[k][v.camera] += e.squaredNorm(), truth_n[k][v.camera] += 2;
        }
        for (const auto& cc : committed.cameras)
          ref_ss[cc.camera] += cc.residual_sigma_px * cc.residual_sigma_px;
      }
      for (int b = 0; b < o.checks; ++b) {
        const int first = o.calibration + 6 * b;  // cam2, cam3, cam2, cam3, cam2, cam3
        std::vector<std::pair<int, std::vector<int>>> checks = {
            {3, {first, first + 1, first + 2, first + 3, first + 4, first + 5}}};
        for (int k = 0; k < 3; ++k) checks.push_back({1, {first + 2 * k, first + 2 * k + 1}});
        for (const auto& [per_pair, placements] : checks) {
          const LineSolveInput check = subset(rig.sim.input, placements);
          for (const double alpha : alphas) {
            RigCheckOptions opt;
            opt.false_alarm_rate = alpha;
            const double t0 = threadCpuSeconds();
            const RigCheck c = checkLineRig(check, committed, opt);
            const double dt = threadCpuSeconds() - t0;
            tallies[{alpha, per_pair}].add(c.verdict);
            if (alpha != 0.001) continue;
            check_time[per_pair].first += dt;
            check_time[per_pair].second += 1;
            Stats& s = stats[per_pair];
            for (const auto& cc : c.cameras) {
              if (dump)
                std::fprintf(dump, "%d %d %d %s %s %.9e %d %.9e %.9e %.9e\n", r, b,
                             placements.front(), cc.camera.c_str(),
                             checkVerdictName(cc.verdict).c_str(), cc.mahalanobis * cc.mahalanobis,
                             cc.change_dof, cc.fit_ratio, cc.free_rms_px, cc.fixed_rms_px);
              if (cc.change_determined) {
                const double d2 = cc.mahalanobis * cc.mahalanobis;
                s.d2.push_back(d2);
                s.rank.push_back(cc.change_dof);
                s.d2_tail.push_back(chiSquareCdf(d2, cc.change_dof));
                ++s.ranks[cc.change_dof];
              }
              if (cc.fit_tested) {
                s.fit_ratio.push_back(cc.fit_ratio);
                s.fit_tail.push_back(fisherCdf(cc.fit_ratio, cc.fit_dof, cc.fit_reference_dof));
              }
              if (cc.camera != moved_cam || !cc.change_determined) continue;
              ++s.judged;
              // The linearisation against a full check of a moved file, at the issue's
              // movement (20″, 0.1 mm), on each rig's first block.
              if (b == 0)
                for (int a = 0; a < kMovementAxes; ++a) {
                  const double magnitude = isRotationAxis(a) ? 20 : 0.1;  // arcsec / mm
                  const Eigen::Matrix<double, 6, 1> d = cc.change - axisMovement(a, magnitude);
                  const RigCheck full =
                      checkLineRig(check, withCameraMoved(committed, moved_cam, a, magnitude), opt);
                  for (const auto& fc : full.cameras)
                    if (fc.camera == moved_cam)
                      s.linearity[a].push_back(
                          {std::sqrt(d.dot(cc.change_weight * d)), fc.mahalanobis});
                }
              for (int a = 0; a < kMovementAxes; ++a) {
                const auto g = grid(a);
                for (size_t m = 0; m < g.size(); ++m) {
                  const Eigen::Matrix<double, 6, 1> d = cc.change - axisMovement(a, g[m]);
                  s.detected.add(a, m,
                                 std::sqrt(d.dot(cc.change_weight * d)) > cc.mahalanobis_limit);
                }
              }
            }
          }
        }
      }
      std::fprintf(stderr, "rig %d of %d done\n", r + 1, o.rigs);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "study_check_line: %s\n", e.what());
    return 1;
  }
  if (dump) std::fclose(dump);
  const int non_base = 2 * rigs_done;
  std::printf(
      "# Rig check on rendered method-L sessions: %d rigs (paper's rig + cam3), %d calibration "
      "placements, %d blocks of 3 placements per pair, noise %.1f grey, blur %.2f px\n\n",
      o.rigs, o.calibration, o.checks, o.noise, o.blur);
  std::printf(
      "detection error vs true centroid %.4f px RMS per axis; detector's predicted σ %.4f px; "
      "calibration σ0 %.4f px; committed 1σ (RMS over axes and cameras) %.2f″ / %.4f mm; %d of "
      "%d views refused by the detector\n\n",
      std::sqrt(det_ss / det_n), std::sqrt(sig_ss / det_n), std::sqrt(sigma0_ss / rigs_done),
      std::sqrt(rot_ss / (3 * non_base)) * kRadToArcsec, std::sqrt(tr_ss / (3 * non_base)), refused,
      views);
  for (const auto& [P, t] : check_time)
    std::printf("checkLineRig: %.2f ms CPU per check with %d placement(s) per pair (mean of %d)\n",
                1e3 * t.first / std::max(1, t.second), P, t.second);
  std::printf("\n");
  std::printf(
      "Residual at the true poses and bars (px per axis, RMS over rigs): | camera | calibration "
      "views | check views | committed residual scale |\n|---|---|---|---|\n");
  for (const auto& [c, x] : truth_ss[0])
    std::printf("| %s | %.5f | %.5f | %.5f |\n", c.c_str(), std::sqrt(x / truth_n[0][c]),
                std::sqrt(truth_ss[1][c] / truth_n[1][c]), std::sqrt(ref_ss[c] / rigs_done));
  std::printf("\n");
  printFalseAlarmHeader("placements per pair");
  for (const auto& [key, t] : tallies) printFalseAlarmRow(key.first, key.second, t);
  std::printf(
      "\nChange and fit tests (any α): the χ²(r) cdf of d² and the F cdf of the fit ratio are "
      "uniform if honest\n\n| placements per pair | directions determined (cameras) | mean d² / "
      "mean r | χ² cdf > 0.99 (1 %%) | > 0.999 (0.1 %%) | mean fit ratio | F cdf > 0.99 (1 %%) | "
      "> 0.999 (0.1 %%) |\n|---|---|---|---|---|---|---|---|\n");
  for (const auto& [P, s] : stats) {
    std::string ranks;
    for (const auto& [rk, n] : s.ranks)
      ranks += (ranks.empty() ? "" : ", ") + std::to_string(rk) + ": " + std::to_string(n);
    double d2 = 0, rk = 0, fr = 0;
    int c99 = 0, c999 = 0, f99 = 0, f999 = 0;
    for (size_t i = 0; i < s.d2.size(); ++i) {
      d2 += s.d2[i], rk += s.rank[i];
      c99 += s.d2_tail[i] > 0.99, c999 += s.d2_tail[i] > 0.999;
    }
    for (size_t i = 0; i < s.fit_ratio.size(); ++i) {
      fr += s.fit_ratio[i];
      f99 += s.fit_tail[i] > 0.99, f999 += s.fit_tail[i] > 0.999;
    }
    const double n = std::max<double>(1, static_cast<double>(s.d2.size()));
    const double nf = std::max<double>(1, static_cast<double>(s.fit_ratio.size()));
    std::printf("| %d | %s | %.2f / %.2f | %.2f %% | %.2f %% | %.3f | %.2f %% | %.2f %% |\n", P,
                ranks.c_str(), d2 / n, rk / n, 100.0 * c99 / n, 100.0 * c999 / n, fr / nf,
                100.0 * f99 / nf, 100.0 * f999 / nf);
  }
  std::printf(
      "\nSmallest movement of %s detected in ≥ 95 %% of the checks at α = 0.001 (grid step ×1.2; "
      "base = cam1's frame: z its optical axis, x roughly along the bar)\n\n| axis | 1 per pair "
      "| 3 per pair |\n|---|---|---|\n",
      moved_cam.c_str());
  for (int a = 0; a < kMovementAxes; ++a) {
    std::printf("| %s |", kAxisName[a]);
    for (int P : {1, 3}) {
      const Stats& s = stats[P];
      printSmallestDetectedCell(a, s.detected.smallestDetected(a, grid(a), s.judged));
    }
    std::printf("\n");
  }
  std::printf(
      "\nThe linearisation: %s's distance against the file moved by 20″ or 0.1 mm, from the "
      "unmoved check's change and weight and from a full check of the moved file (each rig's "
      "first block)\n\n| axis | placements per pair | checks | mean d linearised | mean d full "
      "| largest relative difference |\n|---|---|---|---|---|---|\n",
      moved_cam.c_str());
  for (int a = 0; a < kMovementAxes; ++a)
    for (int P : {1, 3}) {
      const auto& v = stats[P].linearity[a];
      double l = 0, f = 0, worst = 0;
      for (const auto& [x, y] : v) {
        l += x, f += y;
        worst = std::max(worst, std::abs(x - y) / std::max(y, 1e-9));
      }
      const double n = std::max<double>(1, static_cast<double>(v.size()));
      std::printf("| %s | %d | %zu | %.1f | %.1f | %.1f %% |\n", kAxisName[a], P, v.size(), l / n,
                  f / n, 100 * worst);
    }
  return 0;
}
