// Method R: time and memory of the solve against the number of cameras and placements
// (docs/performance.md). Not a unit test; a program that prints a Markdown table.
//
//   bench_solve_scaling [--cameras 2,4,8,16] [--placements 1,5,10] [--repeat 3] [--noise 0.004]
//                       [--threads 0] [--old-repeat 1] [--tolerances]
//
// Each configuration runs in its own forked process, so its peak resident memory is its own:
// the table gives the peak RSS of the solve above the process's RSS before it started. The
// solve runs on simulated observations (true area centroids + N(0, noise²), the detector's
// real noise) so that rendering does not dominate; detection is timed separately on rendered
// views (the daemon detects each view as it arrives, in parallel with acquisition, so it is
// not part of the solve's latency). Stages: closed form (per-view poses + alignment + rod
// poses), joint adjustment, its covariance (the joint adjustment run again with it, minus the
// run without), leave-one-placement-out. Times are wall-clock medians of `repeat` runs on one
// thread, except the last leave-one-out column.
//
// Leave-one-out A/B in the same process (issue 23): "old" re-solves every placement from the
// closed form (LeaveOneOutStart::ClosedForm, the exact re-solve, median of --old-repeat runs),
// "new" re-adjusts from the full joint solution on one thread and on --threads threads (0: the
// hardware's). The second table compares their results: the largest differences of the
// prediction RMS (overall and per view) and of the extrinsics' shifts, whether every skipped
// placement and its reason agree, whether the daemon's leave-one-out gates
// (daemon/common/session_plan.hpp QualityGates: max_leave_one_out_arcsec / _mm) give the same
// verdict, and whether the threaded run is bit-identical to the one-thread run. --tolerances
// states the accuracy study's input 1σ (intrinsics, rod offsets, plate scale) so that the
// weighted passes with refined inputs are compared too.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "calib/core/parallel.hpp"
#include "calib/detect/circle_grid_detector.hpp"
#include "calib/render/render.hpp"
#include "calib/rod/rod_checks.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/rod/rod_solver.hpp"
#include "daemon/common/session_plan.hpp"
#include "tests/calib/rod/rod_test_util.hpp"  // the accuracy study's stated tolerances

using namespace spancal;

namespace {

std::vector<int> parseList(const char* s) {
  std::vector<int> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::atoi(item.c_str()));
  return out;
}

double seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

long rssKb() {
  std::ifstream f("/proc/self/statm");
  long pages = 0, resident = 0;
  f >> pages >> resident;
  return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

struct Config {
  int repeat = 3, old_repeat = 1, threads = 0;
  double noise = 0.004;
  bool tolerances = false;
};

// Leave-one-out, new (warm start) against old (exact re-solve).
struct LooDiff {
  double rms_px = 0;                      // |Δ| overall prediction RMS
  double view_rms_px = 0;                 // largest |Δ| of one view's prediction RMS
  double shift_arcsec = 0, shift_mm = 0;  // largest |Δ| of one camera's shift in one placement
  double max_shift_arcsec[2] = {}, max_shift_mm[2] = {};  // old, new
  int skipped[2] = {};                                    // old, new
  bool skipped_equal = true;  // the same placements skipped, for the same reasons
  bool gate_equal = true;     // the daemon's leave-one-out gates: the same verdict
  bool gate_pass[2] = {};     // old, new
};

bool gatePass(const LeaveOneOutReport& r) {
  const daemon::QualityGates g;
  return r.max_shift_arcsec <= g.max_leave_one_out_arcsec &&
         r.max_shift_mm <= g.max_leave_one_out_mm;
}

LooDiff compare(const LeaveOneOutReport& o, const LeaveOneOutReport& n) {
  LooDiff d;
  d.rms_px = std::abs(o.prediction_rms_px - n.prediction_rms_px);
  d.max_shift_arcsec[0] = o.max_shift_arcsec, d.max_shift_arcsec[1] = n.max_shift_arcsec;
  d.max_shift_mm[0] = o.max_shift_mm, d.max_shift_mm[1] = n.max_shift_mm;
  d.gate_pass[0] = gatePass(o), d.gate_pass[1] = gatePass(n);
  d.gate_equal = d.gate_pass[0] == d.gate_pass[1];
  d.skipped_equal = o.placements.size() == n.placements.size();
  for (size_t p = 0; p < o.placements.size() && d.skipped_equal; ++p) {
    const auto &a = o.placements[p], &b = n.placements[p];
    d.skipped[0] += !a.skipped.empty(), d.skipped[1] += !b.skipped.empty();
    if (a.placement != b.placement || a.skipped != b.skipped ||
        a.predictions.size() != b.predictions.size() || a.shifts.size() != b.shifts.size()) {
      d.skipped_equal = false;
      break;
    }
    for (size_t k = 0; k < a.predictions.size(); ++k)
      d.view_rms_px =
          std::max(d.view_rms_px, std::abs(a.predictions[k].rms_px - b.predictions[k].rms_px));
    for (size_t k = 0; k < a.shifts.size(); ++k) {
      d.shift_arcsec = std::max(
          d.shift_arcsec, std::abs(a.shifts[k].rotation_arcsec - b.shifts[k].rotation_arcsec));
      d.shift_mm =
          std::max(d.shift_mm, std::abs(a.shifts[k].translation_mm - b.shifts[k].translation_mm));
    }
  }
  return d;
}

// Every figure of the two reports bit for bit (the threaded run against one thread).
bool identical(const LeaveOneOutReport& a, const LeaveOneOutReport& b) {
  if (a.placements.size() != b.placements.size() || a.predicted_points != b.predicted_points ||
      a.prediction_rms_px != b.prediction_rms_px || a.max_shift_arcsec != b.max_shift_arcsec ||
      a.max_shift_mm != b.max_shift_mm)
    return false;
  for (size_t p = 0; p < a.placements.size(); ++p) {
    const auto &x = a.placements[p], &y = b.placements[p];
    if (x.skipped != y.skipped || x.predictions.size() != y.predictions.size() ||
        x.shifts.size() != y.shifts.size())
      return false;
    for (size_t k = 0; k < x.predictions.size(); ++k)
      if (x.predictions[k].rms_px != y.predictions[k].rms_px ||
          x.predictions[k].max_px != y.predictions[k].max_px ||
          x.predictions[k].points != y.predictions[k].points)
        return false;
    for (size_t k = 0; k < x.shifts.size(); ++k)
      if (x.shifts[k].rotation_arcsec != y.shifts[k].rotation_arcsec ||
          x.shifts[k].translation_mm != y.shifts[k].translation_mm)
        return false;
  }
  return true;
}

struct Row {
  int cameras = 0, placements = 0, views = 0, circles = 0, parameters = 0;
  double closed_s = 0, joint_s = 0, covariance_s = 0;
  double loo_old_s = 0, loo_s = 0, loo_threads_s = 0;  // old; new on 1 and on `threads`
  int threads = 1;
  LooDiff diff;
  bool threads_identical = true;
  long peak_kb = 0;
  double sigma_t_mm = 0;  // predicted 1σ of the farthest camera's translation
  char error[200] = {};
};

template <class F>
double timed(F&& f) {
  const auto a = std::chrono::steady_clock::now();
  f();
  return seconds(a, std::chrono::steady_clock::now());
}

Row runConfig(int cameras, int placements, const Config& cfg) {
  const int repeat = cfg.repeat;
  const double noise = cfg.noise;
  Row r;
  r.cameras = cameras;
  r.placements = placements;
  const long rss0 = rssKb();
  try {
    RodSimOptions o;
    o.cameras = cameras;
    o.placements = placements;
    o.seed = 7;
    RodSimulation sim = simulateRodRig(o);
    simulateRodObservations(sim.input, sim.truth, CentreModel::AreaCentroid, noise, 11);
    if (cfg.tolerances) stateStudyTolerances(sim.input);
    r.views = static_cast<int>(sim.input.views.size());
    for (const auto& v : sim.input.views) r.circles += static_cast<int>(v.circles.size());
    r.parameters = 6 * (cameras - 1) + 6 * placements;
    std::vector<double> tc, tj, tcov, tl, tlt, tlo;
    RodSolution last;
    for (int k = 0; k < repeat; ++k) {
      RodSolveOptions so;
      so.covariance = false;
      so.threads = 1;
      const auto t0 = std::chrono::steady_clock::now();
      const RodSolution closed = solveRodClosedForm(sim.input, so);
      const auto t1 = std::chrono::steady_clock::now();
      const RodSolution joint = refineRodJoint(sim.input, closed, so);
      const auto t2 = std::chrono::steady_clock::now();
      so.covariance = true;
      const RodSolution with_cov = refineRodJoint(sim.input, closed, so);
      const auto t3 = std::chrono::steady_clock::now();
      LeaveOneOutReport one, many;
      if (placements >= 2) one = leaveOnePlacementOut(sim.input, with_cov, so);
      const auto t4 = std::chrono::steady_clock::now();
      RodSolveOptions st = so;
      st.threads = cfg.threads;
      if (placements >= 2)
        tlt.push_back(timed([&] { many = leaveOnePlacementOut(sim.input, with_cov, st); }));
      tc.push_back(seconds(t0, t1));
      tj.push_back(seconds(t1, t2));
      tcov.push_back(std::max(0.0, seconds(t2, t3) - seconds(t1, t2)));
      tl.push_back(seconds(t3, t4));
      r.sigma_t_mm = with_cov.extrinsics.cameras.back().sigma_translation_mm.norm();
      r.threads_identical = r.threads_identical && identical(one, many);
      r.threads = workerCount(cfg.threads, static_cast<size_t>(placements));
      last = with_cov;
      (void)joint;
    }
    r.closed_s = median(tc);
    r.joint_s = median(tj);
    r.covariance_s = median(tcov);
    r.loo_s = median(tl);
    r.loo_threads_s = median(tlt);
    if (placements >= 2) {
      RodSolveOptions so;
      so.threads = 1;
      const LeaveOneOutReport warm = leaveOnePlacementOut(sim.input, last, so);
      LeaveOneOutReport exact;
      for (int k = 0; k < cfg.old_repeat; ++k)
        tlo.push_back(timed([&] {
          exact = leaveOnePlacementOut(sim.input, last, so, LeaveOneOutStart::ClosedForm);
        }));
      r.loo_old_s = median(tlo);
      r.diff = compare(exact, warm);
    }
  } catch (const std::exception& e) {
    std::snprintf(r.error, sizeof r.error, "%s", e.what());
  }
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  r.peak_kb = ru.ru_maxrss - rss0;
  return r;
}

Row runForked(int cameras, int placements, const Config& cfg) {
  int fd[2];
  if (pipe(fd) != 0) std::abort();
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    const Row r = runConfig(cameras, placements, cfg);
    const ssize_t w = write(fd[1], &r, sizeof r);
    _exit(w == static_cast<ssize_t>(sizeof r) ? 0 : 1);
  }
  close(fd[1]);
  Row r;
  const ssize_t n = read(fd[0], &r, sizeof r);
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (n != static_cast<ssize_t>(sizeof r)) std::snprintf(r.error, sizeof r.error, "child failed");
  return r;
}

// Detection time per view on rendered 1282×1026 frames of the nominal set-up.
double detectionMsPerView(int frames) {
  RodSimOptions o;
  o.cameras = 2;
  o.placements = 1;
  const RodSimulation sim = simulateRodRig(o);
  const CircleGridTarget target(sim.input.target);
  const PlanarScene scene = sceneFromCircleGrid(target);
  const auto& intr = sim.input.cameras[0].intrinsics;
  const Pose T = sim.truth.T_base_rod.at(0);
  RenderOptions ro;
  ro.noise_sigma = 2;
  ro.blur_sigma_px = 0.8;
  ro.supersample = 4;
  const cv::Mat img = render(intr, T, scene, ro);
  CircleGridDetectorOptions dopt;
  dopt.camera = intr;
  std::vector<double> t;
  for (int k = 0; k < frames; ++k) {
    const auto a = std::chrono::steady_clock::now();
    const auto d = detectCircleGrid(img, target, dopt);
    const auto b = std::chrono::steady_clock::now();
    if (!d.found()) std::fprintf(stderr, "detection refused: %s\n", d.reason.c_str());
    t.push_back(seconds(a, b) * 1e3);
  }
  return median(t);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> cams = {2, 4, 8, 16}, pls = {1, 5, 10};
  Config cfg;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (!std::strcmp(argv[i], "--tolerances")) {
      cfg.tolerances = true;
    } else if (has_value && !std::strcmp(argv[i], "--cameras")) {
      cams = parseList(argv[++i]);
    } else if (has_value && !std::strcmp(argv[i], "--placements")) {
      pls = parseList(argv[++i]);
    } else if (has_value && !std::strcmp(argv[i], "--repeat")) {
      cfg.repeat = std::atoi(argv[++i]);
    } else if (has_value && !std::strcmp(argv[i], "--old-repeat")) {
      cfg.old_repeat = std::atoi(argv[++i]);
    } else if (has_value && !std::strcmp(argv[i], "--threads")) {
      cfg.threads = std::atoi(argv[++i]);
    } else if (has_value && !std::strcmp(argv[i], "--noise")) {
      cfg.noise = std::atof(argv[++i]);
    } else {
      std::fprintf(stderr, "unknown option %s\n", argv[i]);
      return 2;
    }
  }
  const double det_ms = detectionMsPerView(10);
  std::printf("# method R solve scaling (noise %.4f px, median of %d, one thread%s)\n\n", cfg.noise,
              cfg.repeat, cfg.tolerances ? ", stated input tolerances" : "");
  std::printf("detection: %.2f ms per 1282×1026 view (median of 10)\n\n", det_ms);
  std::printf(
      "| cameras | placements | views | circles | pose unknowns | closed form (s) | joint (s) | "
      "covariance (s) | leave-one-out, old: closed-form re-solve (s) | leave-one-out, new (s) | "
      "new on N threads (s) | solve total, new (s) | detection, all views (s) | peak memory (MB) "
      "| 1σ farthest camera (mm) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<Row> rows;
  for (int c : cams)
    for (int p : pls) {
      const Row r = runForked(c, p, cfg);
      rows.push_back(r);
      if (r.error[0]) {
        std::printf("| %d | %d | failed: %s |\n", c, p, r.error);
        std::fflush(stdout);
        continue;
      }
      std::printf(
          "| %d | %d | %d | %d | %d | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f (%d) | %.3f | %.2f | "
          "%.1f | %.4f |\n",
          c, p, r.views, r.circles, r.parameters, r.closed_s, r.joint_s, r.covariance_s,
          r.loo_old_s, r.loo_s, r.loo_threads_s, r.threads,
          r.closed_s + r.joint_s + r.covariance_s + r.loo_s, det_ms * r.views / 1e3,
          static_cast<double>(r.peak_kb) / 1024.0, r.sigma_t_mm);
      std::fflush(stdout);
    }
  std::printf(
      "\nLeave-one-out, new (from the joint solution) against old (closed-form re-solve):\n\n"
      "| cameras | placements | max shift old / new (arcsec) | max shift old / new (mm) | "
      "largest Δ shift (arcsec) | largest Δ shift (mm) | Δ prediction RMS (px) | largest Δ view "
      "RMS (px) | skipped old / new, same reasons | daemon gate old / new | N threads = 1 thread "
      "bit for bit |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  LooDiff worst;
  bool all_identical = true;
  for (const Row& r : rows) {
    if (r.error[0] || r.placements < 2) continue;
    const LooDiff& d = r.diff;
    std::printf(
        "| %d | %d | %.4f / %.4f | %.6f / %.6f | %.2e | %.2e | %.2e | %.2e | %d / %d, %s | %s / %s "
        "| %s |\n",
        r.cameras, r.placements, d.max_shift_arcsec[0], d.max_shift_arcsec[1], d.max_shift_mm[0],
        d.max_shift_mm[1], d.shift_arcsec, d.shift_mm, d.rms_px, d.view_rms_px, d.skipped[0],
        d.skipped[1], d.skipped_equal ? "yes" : "NO", d.gate_pass[0] ? "pass" : "fail",
        d.gate_pass[1] ? "pass" : "fail", r.threads_identical ? "yes" : "NO");
    worst.shift_arcsec = std::max(worst.shift_arcsec, d.shift_arcsec);
    worst.shift_mm = std::max(worst.shift_mm, d.shift_mm);
    worst.rms_px = std::max(worst.rms_px, d.rms_px);
    worst.view_rms_px = std::max(worst.view_rms_px, d.view_rms_px);
    worst.skipped_equal = worst.skipped_equal && d.skipped_equal;
    worst.gate_equal = worst.gate_equal && d.gate_equal;
    all_identical = all_identical && r.threads_identical;
  }
  std::printf(
      "\nlargest difference new vs old: shift %.3e arcsec, %.3e mm; prediction RMS %.3e px, one "
      "view's %.3e px; skipped placements and reasons %s; gate verdicts %s; threaded runs %s\n",
      worst.shift_arcsec, worst.shift_mm, worst.rms_px, worst.view_rms_px,
      worst.skipped_equal ? "equal" : "DIFFER", worst.gate_equal ? "equal" : "DIFFER",
      all_identical ? "bit-identical to one thread" : "NOT identical to one thread");
  return worst.skipped_equal && worst.gate_equal && all_identical ? 0 : 1;
}
