// The closed-form disc-centroid model of method L (calib/line/disc_centroid_jacobian.hpp)
// against the Jet path it replaces (discImageCentroid through DiscCentroidReprojection): value
// and every partial (pose, intrinsics, scale), on discs harder than the bar's (method R's rig:
// Ø15-Ø60, tilts to 50°, large distortion and skew) and on the bar's own sessions, where 8 rim
// samples must equal 16.
#include <gtest/gtest.h>

#include <ceres/autodiff_cost_function.h>

#include <cmath>
#include <random>

#include "calib/core/pose.hpp"
#include "calib/line/disc_centroid_jacobian.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/optim/pose_math.hpp"

namespace spancal {
namespace {

// Every input a block: lin, dist, T_cam_target (angle-axis + t), scale.
template <class Model>
struct AllBlocks {
  Model model;
  template <typename T>
  bool operator()(const T* lin, const T* dist, const T* pose6, const T* scale, T* r) const {
    T R[9], t[3];
    pose6ToRt(pose6, R, t);
    return model(lin, dist, R, t, scale[0], r);
  }
};

template <class Model>
Eigen::Matrix<double, 2, 17> jacobianOf(const Model& m, std::array<double, 5> lin,
                                        std::array<double, 5> dist, std::array<double, 6> pose6,
                                        double scale, Eigen::Vector2d* value) {
  ceres::AutoDiffCostFunction<AllBlocks<Model>, 2, 5, 5, 6, 1> cost(new AllBlocks<Model>{m});
  const double* params[] = {lin.data(), dist.data(), pose6.data(), &scale};
  Eigen::Matrix<double, 2, 5, Eigen::RowMajor> Jl, Jd;
  Eigen::Matrix<double, 2, 6, Eigen::RowMajor> Jp;
  Eigen::Matrix<double, 2, 1> Js;
  double* jac[] = {Jl.data(), Jd.data(), Jp.data(), Js.data()};
  EXPECT_TRUE(cost.Evaluate(params, value->data(), jac));
  Eigen::Matrix<double, 2, 17> J;
  J << Jl, Jd, Jp, Js;
  return J;
}

struct Disc {
  std::array<double, 5> lin, dist;
  std::array<double, 6> pose6;
  CirclePoint c;
};

// Discs on method R's rig (f = 1601 px, 740-850 mm), with distortion and skew far beyond any
// lens here so every term of the derivative matters.
std::vector<Disc> hardDiscs(int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  std::vector<Disc> out;
  const double diams[] = {15, 30, 60};
  for (int i = 0; i < n; ++i) {
    Disc d;
    d.lin = {1601.6 + 50 * U(rng), 1602.1 + 50 * U(rng), 641 + 20 * U(rng), 513 + 20 * U(rng),
             2 * U(rng)};
    d.dist = {-0.2 + 0.1 * U(rng), 0.1 * U(rng), 0.01 * U(rng), 0.01 * U(rng), 0.05 * U(rng)};
    Eigen::Vector3d axis(U(rng), U(rng), 0.3 * U(rng));
    axis = axis.normalized() * (0.5 + 0.5 * U(rng)) * 50.0 * M_PI / 180.0;
    d.pose6 = {axis.x(), axis.y(), axis.z(), 100 * U(rng), 100 * U(rng), 795 + 55 * U(rng)};
    d.c = {150 * U(rng), 150 * U(rng), diams[i % 3], 600 + 10 * U(rng), 500 + 10 * U(rng)};
    out.push_back(d);
  }
  return out;
}

TEST(DiscCentroidJacobian, ValueAndEveryPartialEqualTheJetPath) {
  double worst_value = 0, worst_rel = 0;
  for (const Disc& d : hardDiscs(60)) {
    for (const int K : {8, 16}) {
      Eigen::Vector2d v_jet, v_fast;
      const auto Jj =
          jacobianOf(DiscCentroidReprojection{d.c, K}, d.lin, d.dist, d.pose6, 1.03, &v_jet);
      const auto Jf = jacobianOf(DiscCentroidFast{d.c, K}, d.lin, d.dist, d.pose6, 1.03, &v_fast);
      worst_value = std::max(worst_value, (v_jet - v_fast).cwiseAbs().maxCoeff());
      // Column by column, relative to the column's size (pose columns are px per rad, the
      // focal length's px per px): each partial as accurate as the Jets' own rounding.
      for (int j = 0; j < 17; ++j) {
        const double scale = std::max(1e-6, Jj.col(j).norm());
        worst_rel = std::max(worst_rel, (Jj.col(j) - Jf.col(j)).norm() / scale);
      }
    }
  }
  std::printf("fast vs Jets: value %.2e px, Jacobian %.2e relative (worst column)\n", worst_value,
              worst_rel);
  EXPECT_LT(worst_value, 1e-9);
  EXPECT_LT(worst_rel, 1e-8);
}

// The closed-form value path (doubles) is the Jet path's value, and a wrong partial would
// show: perturbing one input moves the value as the partial says.
TEST(DiscCentroidJacobian, PartialsMatchFiniteDifferences) {
  const Disc d = hardDiscs(1).front();
  Eigen::Vector2d v0;
  const auto J = jacobianOf(DiscCentroidFast{d.c, 8}, d.lin, d.dist, d.pose6, 1.0, &v0);
  std::array<double, 17> x{};
  for (int i = 0; i < 5; ++i) x[i] = d.lin[i], x[5 + i] = d.dist[i];
  for (int i = 0; i < 6; ++i) x[10 + i] = d.pose6[i];
  x[16] = 1.0;
  const double steps[] = {1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-6, 1e-6, 1e-7, 1e-7,
                          1e-6, 1e-7, 1e-7, 1e-7, 1e-4, 1e-4, 1e-4, 1e-7};
  for (int j = 0; j < 17; ++j) {
    Eigen::Vector2d vp, vm;
    for (int sgn : {1, -1}) {
      auto y = x;
      y[j] += sgn * steps[j];
      double R[9], t[3], px[2];
      pose6ToRt(y.data() + 10, R, t);
      DiscCentroidFast{d.c, 8}(y.data(), y.data() + 5, R, t, y[16], px);
      (sgn > 0 ? vp : vm) = {px[0], px[1]};
    }
    const Eigen::Vector2d fd = (vp - vm) / (2 * steps[j]);
    EXPECT_LT((fd - J.col(j)).norm(), 1e-5 * std::max(1.0, J.col(j).norm())) << "column " << j;
  }
}

// On the bar's sessions (Ø6 / Ø9 mm at ~1 m), 8 rim samples give the 16-sample centroid.
TEST(DiscCentroidJacobian, EightRimSamplesEqualSixteenOnTheBar) {
  LineSimConfig cfg;
  cfg.free.enabled = true;  // rolls up to 40°, the obliquest views the study renders
  cfg.evaluation_placements = 0;
  const LineSimSession s = simulateLineSession(cfg);
  const BarTarget target(s.input.target);
  double worst = 0, bias = 0, rounding = 0;
  int n = 0;
  for (const auto& pl : s.placements)
    for (const auto& cam : s.truth) {
      Pose T_base_target;
      barScene(target, pl, 0, 1, &T_base_target);
      const Pose T = cam.T_base_cam.inverse() * T_base_target;
      Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = T.rotation();
      const Eigen::Vector3d t = T.translation();
      const auto lin = cam.intrinsics.linearArray();
      const auto dist = cam.intrinsics.dist.asArray();
      for (int id = 0; id < target.size(); ++id) {
        const CirclePoint c{target.position(id), 0, target.diameter(id), 0, 0};
        double r16[2], r8[2], rc[2], f16[2];
        DiscCentroidReprojection{c, 16}(lin.data(), dist.data(), R.data(), t.data(), 1.0, r16);
        DiscCentroidFast{c, 8}(lin.data(), dist.data(), R.data(), t.data(), 1.0, r8);
        DiscCentroidFast{c, 16}(lin.data(), dist.data(), R.data(), t.data(), 1.0, f16);
        rounding = std::max({rounding, std::abs(r16[0] - f16[0]), std::abs(r16[1] - f16[1])});
        PointReprojection{c}(lin.data(), dist.data(), R.data(), t.data(), 1.0, rc);
        worst = std::max({worst, std::abs(r16[0] - r8[0]), std::abs(r16[1] - r8[1])});
        bias = std::max(bias, std::hypot(r16[0] - rc[0], r16[1] - rc[1]));
        ++n;
      }
    }
  std::printf(
      "%d discs: |K=8 - K=16| max %.2e px (both K=16: %.2e px; perspective bias up to "
      "%.4f px)\n",
      n, worst, rounding, bias);
  EXPECT_GT(bias, 1e-3);  // the model has something to model
  EXPECT_LT(worst, 1e-10);
}

}  // namespace
}  // namespace spancal
