// Method L's residuals (calib/line/bar_costs.hpp): one functor per chain with the intrinsics and
// the bar's scale as blocks. Its Jacobians equal Ceres' AutoDiffCostFunction of the same functor
// with every block a Jet; held inputs (no Jacobian asked for them) give the same numbers from
// Jets over the pose blocks only — what a problem with those blocks constant asks for.
#include <gtest/gtest.h>

#include <ceres/ceres.h>

#include <array>
#include <atomic>
#include <random>

#include "calib/line/bar_costs.hpp"

namespace spancal {
namespace {

// The functor on Jets of every block, as ceres::AutoDiffCostFunction requires (one scalar type).
template <class Chain>
struct AllJets {
  Chain chain;
  template <typename T>
  bool operator()(const T* cam6, const T* bar5, const T* roll, const T* lin, const T* dist,
                  const T* scale, T* r) const {
    return chain(cam6, bar5, roll, lin, dist, scale, r);
  }
};

struct Case {
  std::array<double, 6> cam6{};
  std::array<double, 5> bar5{}, lin{}, dist{};
  double roll = 0, scale = 1;
  CirclePoint p;
};

// A camera 400 mm beside the base turned to a bar ~1 m away (the paper's rig), with distortion.
Case makeCase(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-1, 1);
  Case c;
  c.cam6 = {0.02 * U(rng), -0.38 + 0.02 * U(rng), 0.01 * U(rng), 400 + U(rng), 5 * U(rng), 60};
  c.bar5 = {-200 + 20 * U(rng), 10 * U(rng), 1000 + 50 * U(rng), 1.5 + 0.1 * U(rng), 0.1 * U(rng)};
  c.roll = 0.3 * U(rng);
  c.lin = {5934 + U(rng), 5934 + U(rng), 1296 + U(rng), 972 + U(rng), 0};
  c.dist = {-0.1 + 0.01 * U(rng), 0.2, 1e-4, -1e-4, 0};
  c.scale = 1 + 1e-4 * U(rng);
  c.p = circlePoint(100 + 40 * U(rng), 0, 6, {1300 + 100 * U(rng), 980 + 100 * U(rng)});
  return c;
}

template <class Model>
void expectSameJacobians() {
  std::mt19937 rng(5);
  for (int k = 0; k < 20; ++k) {
    Case c = makeCase(rng);
    std::unique_ptr<ceres::CostFunction> mine(BarCameraCost<Model>::Create(Model{c.p}));
    ceres::AutoDiffCostFunction<AllJets<BarCameraCost<Model>>, 2, 6, 5, 1, 5, 5, 1> ref(
        new AllJets<BarCameraCost<Model>>{{Model{c.p}}});
    const double* x[] = {c.cam6.data(), c.bar5.data(), &c.roll,
                         c.lin.data(),  c.dist.data(), &c.scale};
    const int sizes[] = {6, 5, 1, 5, 5, 1};
    std::array<std::vector<double>, 6> Jm, Jr, Jh;
    double* pm[6];
    double* pr[6];
    double* ph[6];
    for (size_t b = 0; b < 6; ++b) {
      Jm[b].assign(2 * static_cast<size_t>(sizes[b]), 0);
      Jr[b].assign(2 * static_cast<size_t>(sizes[b]), 0);
      Jh[b].assign(2 * static_cast<size_t>(sizes[b]), 0);
      pm[b] = Jm[b].data(), pr[b] = Jr[b].data(), ph[b] = b < 3 ? Jh[b].data() : nullptr;
    }
    double rm[2], rr[2], rh[2], rv[2];
    ASSERT_TRUE(mine->Evaluate(x, rm, pm));
    ASSERT_TRUE(ref.Evaluate(x, rr, pr));
    ASSERT_TRUE(mine->Evaluate(x, rh, ph));  // inputs held
    ASSERT_TRUE(mine->Evaluate(x, rv, nullptr));
    for (int o = 0; o < 2; ++o) {
      EXPECT_EQ(rm[o], rr[o]);
      EXPECT_EQ(rh[o], rr[o]);
      EXPECT_NEAR(rv[o], rr[o], 1e-9);  // plain doubles: the same formulas, rounded apart
    }
    for (size_t b = 0; b < 6; ++b)
      for (size_t i = 0; i < Jm[b].size(); ++i) {
        EXPECT_EQ(Jm[b][i], Jr[b][i]) << "block " << b << " entry " << i;
        if (b < 3) {
          EXPECT_EQ(Jh[b][i], Jr[b][i]) << "held inputs, block " << b << " entry " << i;
        }
      }
  }
}

TEST(BarCosts, JacobiansAreAutoDiffsWithTheInputsHeldOrNot) {
  expectSameJacobians<PointReprojection>();
  expectSameJacobians<DiscCentroidFast>();
  expectSameJacobians<DiscCentroidReprojection>();
}

// How many partials the Jets carried, by evaluation.
std::atomic<int> jets_pose_only{0}, jets_with_inputs{0};

struct CountingModel {
  CirclePoint c;
  template <typename T>
  bool operator()(const T* lin, const T* dist, const T* R, const T* t, const T& scale, T* r) const {
    if constexpr (!std::is_same_v<T, double>) {
      constexpr int n = static_cast<int>(decltype(T::v)::RowsAtCompileTime);
      (n == 12 ? jets_pose_only : jets_with_inputs) += 1;
    }
    return PointReprojection{c}(lin, dist, R, t, scale, r);
  }
};

TEST(BarCosts, HeldInputsAreNotDifferentiatedInASolve) {
  std::mt19937 rng(9);
  Case c = makeCase(rng);
  std::vector<CirclePoint> pts;
  for (int i = 0; i < 10; ++i) {
    CirclePoint p = circlePoint(40.0 * i, 0, 6, {0, 0});
    p.u = p.v = 0;
    double r[2];
    const double* x[] = {c.cam6.data(), c.bar5.data(), &c.roll,
                         c.lin.data(),  c.dist.data(), &c.scale};
    std::unique_ptr<ceres::CostFunction> f(
        BarCameraCost<PointReprojection>::Create(PointReprojection{p}));
    ASSERT_TRUE(f->Evaluate(x, r, nullptr));
    p.u = r[0] + 0.01, p.v = r[1] - 0.01;
    pts.push_back(p);
  }
  for (const bool refine_focal : {false, true}) {
    jets_pose_only = jets_with_inputs = 0;
    Case s = c;
    ceres::Problem problem;
    for (const auto& p : pts)
      problem.AddResidualBlock(BarCameraCost<CountingModel>::Create(CountingModel{p}), nullptr,
                               s.cam6.data(), s.bar5.data(), &s.roll, s.lin.data(), s.dist.data(),
                               &s.scale);
    problem.SetParameterBlockConstant(s.cam6.data());
    if (!refine_focal) problem.SetParameterBlockConstant(s.lin.data());
    problem.SetParameterBlockConstant(s.dist.data());
    problem.SetParameterBlockConstant(&s.scale);
    ceres::Solver::Options o;
    o.max_num_iterations = 3;
    ceres::Solver::Summary sum;
    ceres::Solve(o, &problem, &sum);
    EXPECT_GT(jets_pose_only + jets_with_inputs, 0);
    if (refine_focal) {
      EXPECT_EQ(jets_pose_only, 0);
      EXPECT_GT(jets_with_inputs, 0);
    } else {
      EXPECT_GT(jets_pose_only, 0);
      EXPECT_EQ(jets_with_inputs, 0);
    }
  }
}

}  // namespace
}  // namespace spancal
