// Google Benchmark: method R pose estimation (one view, 49 circles) and full solves
// (2 cameras, 5 placements), on synthetic observations at 0.05 px.
#include <benchmark/benchmark.h>

#include "calib/optim/pose_refinement.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/rod/rod_solver.hpp"

namespace {

using namespace spancal;

RodSimulation makeCase(int placements) {
  RodSimOptions o;
  o.placements = placements;
  o.seed = 11;
  RodSimulation sim = simulateRodRig(o);
  simulateRodObservations(sim.input, sim.truth, CentreModel::AreaCentroid, 0.05, 12);
  return sim;
}

void BM_TargetPose(benchmark::State& state) {
  const RodSimulation sim = makeCase(1);
  const CircleGridTarget target(sim.input.target);
  TargetPoseOptions opt;
  opt.centre_model = state.range(0) ? CentreModel::AreaCentroid : CentreModel::ProjectedCentre;
  for (auto _ : state) {
    auto r = estimateTargetPose(sim.input.cameras[0].intrinsics, target, sim.input.views[0].circles,
                                opt, "bench");
    benchmark::DoNotOptimize(r);
  }
  state.SetLabel(state.range(0) ? "homography+LM, centroid model" : "homography+LM, point model");
}
BENCHMARK(BM_TargetPose)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_ClosedForm(benchmark::State& state) {
  const RodSimulation sim = makeCase(5);
  for (auto _ : state) benchmark::DoNotOptimize(solveRodClosedForm(sim.input));
  state.SetLabel("2 cameras, 5 placements");
}
BENCHMARK(BM_ClosedForm)->Unit(benchmark::kMillisecond);

void BM_JointSolve(benchmark::State& state) {
  const RodSimulation sim = makeCase(5);
  RodSolveOptions opt;
  opt.centre_model = state.range(0) ? CentreModel::AreaCentroid : CentreModel::ProjectedCentre;
  for (auto _ : state) benchmark::DoNotOptimize(solveRodJoint(sim.input, opt));
  state.SetLabel(state.range(0) ? "closed form + joint + covariance, centroid model"
                                : "closed form + joint + covariance, point model");
}
BENCHMARK(BM_JointSolve)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
