// Method R: time and memory of the solve against the number of cameras and placements
// (docs/performance.md). Not a unit test; a program that prints a Markdown table.
//
//   bench_solve_scaling [--cameras 2,4,8,16] [--placements 1,5,10] [--repeat 3] [--noise 0.004]
//
// Each configuration runs in its own forked process, so its peak resident memory is its own:
// the table gives the peak RSS of the solve above the process's RSS before it started. The
// solve runs on simulated observations (true area centroids + N(0, noise²), the detector's
// real noise) so that rendering does not dominate; detection is timed separately on rendered
// views (the daemon detects each view as it arrives, in parallel with acquisition, so it is
// not part of the solve's latency). Stages: closed form (per-view poses + alignment + rod
// poses), joint adjustment, its covariance (the joint adjustment run again with it, minus the
// run without), leave-one-placement-out. Times are wall-clock medians of `repeat` runs on one
// thread.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "calib/detect/circle_grid_detector.hpp"
#include "calib/render/render.hpp"
#include "calib/rod/rod_checks.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/rod/rod_solver.hpp"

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

struct Row {
  int cameras = 0, placements = 0, views = 0, circles = 0, parameters = 0;
  double closed_s = 0, joint_s = 0, covariance_s = 0, loo_s = 0;
  long peak_kb = 0;
  double sigma_t_mm = 0;  // predicted 1σ of the farthest camera's translation
  char error[200] = {};
};

Row runConfig(int cameras, int placements, int repeat, double noise) {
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
    r.views = static_cast<int>(sim.input.views.size());
    for (const auto& v : sim.input.views) r.circles += static_cast<int>(v.circles.size());
    r.parameters = 6 * (cameras - 1) + 6 * placements;
    std::vector<double> tc, tj, tcov, tl;
    for (int k = 0; k < repeat; ++k) {
      RodSolveOptions so;
      so.covariance = false;
      const auto t0 = std::chrono::steady_clock::now();
      const RodSolution closed = solveRodClosedForm(sim.input, so);
      const auto t1 = std::chrono::steady_clock::now();
      const RodSolution joint = refineRodJoint(sim.input, closed, so);
      const auto t2 = std::chrono::steady_clock::now();
      so.covariance = true;
      const RodSolution with_cov = refineRodJoint(sim.input, closed, so);
      const auto t3 = std::chrono::steady_clock::now();
      if (placements >= 2) leaveOnePlacementOut(sim.input, with_cov, so);
      const auto t4 = std::chrono::steady_clock::now();
      tc.push_back(seconds(t0, t1));
      tj.push_back(seconds(t1, t2));
      tcov.push_back(std::max(0.0, seconds(t2, t3) - seconds(t1, t2)));
      tl.push_back(seconds(t3, t4));
      r.sigma_t_mm = with_cov.extrinsics.cameras.back().sigma_translation_mm.norm();
      (void)joint;
    }
    r.closed_s = median(tc);
    r.joint_s = median(tj);
    r.covariance_s = median(tcov);
    r.loo_s = median(tl);
  } catch (const std::exception& e) {
    std::snprintf(r.error, sizeof r.error, "%s", e.what());
  }
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  r.peak_kb = ru.ru_maxrss - rss0;
  return r;
}

Row runForked(int cameras, int placements, int repeat, double noise) {
  int fd[2];
  if (pipe(fd) != 0) std::abort();
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    const Row r = runConfig(cameras, placements, repeat, noise);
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
  int repeat = 3;
  double noise = 0.004;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--cameras"))
      cams = parseList(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--placements"))
      pls = parseList(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--repeat"))
      repeat = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--noise"))
      noise = std::atof(argv[i + 1]);
    else {
      std::fprintf(stderr, "unknown option %s\n", argv[i]);
      return 2;
    }
  }
  const double det_ms = detectionMsPerView(10);
  std::printf("# method R solve scaling (noise %.4f px, median of %d, one thread)\n\n", noise,
              repeat);
  std::printf("detection: %.2f ms per 1282×1026 view (median of 10)\n\n", det_ms);
  std::printf(
      "| cameras | placements | views | circles | pose unknowns | closed form (s) | joint (s) | "
      "covariance (s) | leave-one-out (s) | solve total (s) | detection, all views (s) | peak "
      "memory (MB) | 1σ farthest camera (mm) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (int c : cams)
    for (int p : pls) {
      const Row r = runForked(c, p, repeat, noise);
      if (r.error[0]) {
        std::printf("| %d | %d | failed: %s |\n", c, p, r.error);
        std::fflush(stdout);
        continue;
      }
      std::printf(
          "| %d | %d | %d | %d | %d | %.3f | %.3f | %.3f | %.3f | %.3f | %.2f | %.1f | %.4f |\n", c,
          p, r.views, r.circles, r.parameters, r.closed_s, r.joint_s, r.covariance_s, r.loo_s,
          r.closed_s + r.joint_s + r.covariance_s + r.loo_s, det_ms * r.views / 1e3,
          static_cast<double>(r.peak_kb) / 1024.0, r.sigma_t_mm);
      std::fflush(stdout);
    }
  return 0;
}
