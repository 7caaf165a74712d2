// Method L timings: the bar detector on one rendered 1392x1040 view, the linear solution and
// the whole solve (linear + joint adjustment + covariance) for the paper's 40 placements.
#include <benchmark/benchmark.h>

#include "calib/line/line_detector.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"

using namespace spancal;

namespace {

const LineSimSession& session() {
  static const LineSimSession s = [] {
    LineSimConfig cfg;
    cfg.noise_px = 0.02;
    return simulateLineSession(cfg);
  }();
  return s;
}

void BM_LineLinear40(benchmark::State& state) {
  const auto& s = session();
  LineSolveOptions opt;
  for (auto _ : state) {
    // The linear part alone: completion + eight-point + decomposition + scale.
    const BarTarget target(s.input.target);
    std::vector<CompletedView> a, b;
    for (const auto& v : s.input.views)
      (v.camera == "cam1" ? a : b)
          .push_back(completeView(target, s.input.cameras[v.camera == "cam1" ? 0 : 1].intrinsics, v,
                                  opt.linear.completion));
    benchmark::DoNotOptimize(solvePairLinear(target, a, b, opt.linear));
  }
}
BENCHMARK(BM_LineLinear40)->Unit(benchmark::kMillisecond);

void BM_LineSolve40(benchmark::State& state) {
  const auto& s = session();
  for (auto _ : state) benchmark::DoNotOptimize(solveLine(s.input));
}
BENCHMARK(BM_LineSolve40)->Unit(benchmark::kMillisecond);

void BM_LineSolve40NoCovariance(benchmark::State& state) {
  const auto& s = session();
  LineSolveOptions opt;
  opt.bundle.covariance = false;
  for (auto _ : state) benchmark::DoNotOptimize(solveLine(s.input, opt));
}
BENCHMARK(BM_LineSolve40NoCovariance)->Unit(benchmark::kMillisecond);

void BM_LineDetector(benchmark::State& state) {
  static const LineSimSession s = [] {
    LineSimConfig cfg;
    cfg.placements = 1;
    cfg.evaluation_placements = 0;
    cfg.render = true;
    return simulateLineSession(cfg);
  }();
  const BarTarget target(s.input.target);
  const auto& im = s.images.front();
  for (auto _ : state)
    benchmark::DoNotOptimize(
        detectBar(im.image, target, s.input.cameras[0].intrinsics, im.camera, 0));
}
BENCHMARK(BM_LineDetector)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
