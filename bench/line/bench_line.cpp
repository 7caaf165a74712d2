// Method L timings: the bar detector on one rendered 1392x1040 view, the linear solution and
// the whole solve (linear + joint adjustment + covariance) for the paper's 40 placements, and
// the leave-one-placement-out check. The solves take the disc model's derivative path as their
// argument — 0: closed form (disc_centroid_jacobian.hpp), 1: the pre-issue-23 Jets — so old and
// new run on the same data in one process (A/B, docs/performance.md); before the timings, the
// two paths' solutions are compared and the differences printed.
#include <benchmark/benchmark.h>

#include <cstdio>

#include "calib/line/line_checks.hpp"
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

// With stated tolerances: every camera's intrinsics at a good separate calibration's 1σ
// (fx, fy, cx, cy 0.3 px; k1 1e-3; p1, p2 2e-4) and the bar's pitch at 1e-5: the weighted
// passes of line_bundle.hpp.
LineSolveInput withTolerances(LineSolveInput in) {
  IntrinsicsCovariance C = IntrinsicsCovariance::Zero();
  const double s[10] = {0.3, 0.3, 0.3, 0.3, 0, 1e-3, 0, 2e-4, 2e-4, 0};
  for (int i = 0; i < 10; ++i) C(i, i) = s[i] * s[i];
  for (const auto& c : in.cameras) in.uncertainty.intrinsics[c.name] = C;
  in.uncertainty.spacing_scale_sigma = 1e-5;
  return in;
}

LineSolveOptions pathOptions(int64_t path, bool covariance = true) {
  LineSolveOptions opt;
  opt.bundle.disc_jacobian = path == 0 ? DiscJacobian::Analytic : DiscJacobian::Jets;
  opt.bundle.covariance = covariance;
  return opt;
}

void BM_LineSolve40(benchmark::State& state) {
  const auto& s = session();
  const LineSolveOptions opt = pathOptions(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(solveLine(s.input, opt));
}
BENCHMARK(BM_LineSolve40)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_LineSolve40NoCovariance(benchmark::State& state) {
  const auto& s = session();
  const LineSolveOptions opt = pathOptions(state.range(0), false);
  for (auto _ : state) benchmark::DoNotOptimize(solveLine(s.input, opt));
}
BENCHMARK(BM_LineSolve40NoCovariance)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_LineSolve40Tolerances(benchmark::State& state) {
  static const LineSolveInput in = withTolerances(session().input);
  const LineSolveOptions opt = pathOptions(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(solveLine(in, opt));
}
BENCHMARK(BM_LineSolve40Tolerances)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Leave-one-placement-out of the 40-placement session (40 re-solves), on 1 and 2 threads, the
// closed-form path.
void BM_LineLeaveOneOut40(benchmark::State& state) {
  const auto& s = session();
  static const LineSolveReport rep = solveLineDetailed(s.input);
  for (auto _ : state)
    benchmark::DoNotOptimize(
        leaveOnePlacementOut(s.input, {}, rep, 0, static_cast<int>(state.range(0))));
}
BENCHMARK(BM_LineLeaveOneOut40)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The two paths' solutions on the benchmark's sessions, before any timing.
void printPathDifferences() {
  for (const bool tol : {false, true}) {
    const LineSolveInput in = tol ? withTolerances(session().input) : session().input;
    const LineSolveReport a = solveLineDetailed(in, pathOptions(0));
    const LineSolveReport b = solveLineDetailed(in, pathOptions(1));
    const auto d = poseDifference(posesOf(a.adjusted).at("cam2"), posesOf(b.adjusted).at("cam2"));
    const auto &ca = a.adjusted.cameras[1], &cb = b.adjusted.cameras[1];
    std::printf(
        "A/B %s: closed form vs Jets: cam2 differs %.2e\" / %.2e mm; sigma0 %.9f / %.9f px; "
        "1sigma %.5f\" %.6f mm / %.5f\" %.6f mm; passes %d / %d\n",
        tol ? "stated tolerances" : "exact intrinsics", d.rotation_arcsec, d.translation_mm,
        a.adjusted.sigma0_px, b.adjusted.sigma0_px, ca.sigma_rotation_arcsec.norm(),
        ca.sigma_translation_mm.norm(), cb.sigma_rotation_arcsec.norm(),
        cb.sigma_translation_mm.norm(), a.refined.passes, b.refined.passes);
  }
}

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

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  printPathDifferences();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
