#pragma once
// The residuals of method L (Liu, Zhang, Wei 2008): one point of the bar seen by one camera,
// predicted − observed (px), through a pose chain of the paper's eq. (8) and a measurement model
// of calib/optim/reprojection_costs.hpp — PointReprojection, the projected centre of the paper's
// eq. (9), or the disc's area centroid (DiscCentroidFast, disc_centroid_jacobian.hpp, in closed
// form; DiscCentroidReprojection on Jets), the model line_bundle.hpp explains. Used by the
// bundle adjustment (line_bundle.cpp) and the rig check (calib/check/line_check.hpp).
//
// Parameter blocks, in this order:
//   base_cam6 (BarCameraCost only) — T_base_cam, pose6 = [angle-axis, t mm] (pose.hpp);
//   bar5  — the placement's bar of eq. (7): its first point P_f (mm, base frame) and the angles
//           (α, β) of its direction d = (cos β sin α, cos β cos α, sin β);
//   roll  — beyond the paper: the display's roll about the bar (rad, BarPlacement::planeNormal()),
//           the plane of the discs the area centroid needs; the point model ignores it;
//   lin, dist — the camera's intrinsics, fx fy cx cy skew and k1 k2 p1 p2 k3 (camera.hpp);
//   scale — the bar's spacing scale (1 = as specified; positions and diameters scale with it).
// A bar point s mm from P_f is P_f + scale·s·d: the target-plane point (scale·s, 0) of
// T_base_bar = (barFrame, P_f), so the circle models apply unchanged. Base camera (BarBaseCost):
// T_cam_bar = T_base_bar; any other (BarCameraCost): T_cam_bar = T_base_cam⁻¹ T_base_bar.
//
// The intrinsics and the scale are always blocks: which blocks are estimated is the problem's
// configuration (SetParameterBlockConstant, SubsetManifold), as for reprojection_costs.hpp's
// chains — one functor per chain, whether the inputs are held or refined with priors. Ceres asks
// for no Jacobian of a constant block; BarChainCostFunction then carries partials of the pose
// blocks only (Jets of 6 or 12 instead of 17 or 23, and DiscCentroidFast skips the distortion's
// partials), so held inputs cost what constants inside the functor cost, with the same numbers.
#include <ceres/jet.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <utility>

#include "calib/line/disc_centroid_jacobian.hpp"
#include "calib/optim/pose_math.hpp"
#include "calib/optim/reprojection_costs.hpp"

namespace spancal {

// The display frame of a placement, row-major: columns d (the bar, eq. 7), n × d, n (the plane
// normal, BarPlacement::planeNormal()).
template <typename T>
void barFrame(const T* bar5, const T* roll, T* R) {
  using std::cos, std::sin, std::sqrt;
  const T cb = cos(bar5[4]);
  const T d[3] = {cb * sin(bar5[3]), cb * cos(bar5[3]), sin(bar5[4])};
  T n0[3] = {d[2] * d[0], d[2] * d[1], T(-1) + d[2] * d[2]};
  const T len = sqrt(n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2]);
  for (auto& v : n0) v /= len;
  const T e[3] = {d[1] * n0[2] - d[2] * n0[1], d[2] * n0[0] - d[0] * n0[2],
                  d[0] * n0[1] - d[1] * n0[0]};
  const T c = cos(roll[0]), s = sin(roll[0]);
  const T n[3] = {c * n0[0] + s * e[0], c * n0[1] + s * e[1], c * n0[2] + s * e[2]};
  const T y[3] = {n[1] * d[2] - n[2] * d[1], n[2] * d[0] - n[0] * d[2], n[0] * d[1] - n[1] * d[0]};
  for (int i = 0; i < 3; ++i) R[3 * i] = d[i], R[3 * i + 1] = y[i], R[3 * i + 2] = n[i];
}

// T_cam_bar = T_base_cam⁻¹ T_base_bar as (R row-major, t), for T_base_cam = (Rbc row-major, tbc).
template <typename T>
void cameraFromBar(const T* Rbc, const T* tbc, const T* bar5, const T* roll, T* R, T* t) {
  T Rbt[9];
  barFrame(bar5, roll, Rbt);
  mulTransposeA(Rbc, Rbt, R);
  const T q[3] = {bar5[0] - tbc[0], bar5[1] - tbc[1], bar5[2] - tbc[2]};
  for (int i = 0; i < 3; ++i) t[i] = Rbc[i] * q[0] + Rbc[3 + i] * q[1] + Rbc[6 + i] * q[2];
}

// The model's prediction with the inputs in the pose's scalar type (a held input, U = double, is
// a constant Jet).
template <class Model, typename T, typename U>
bool predictBarPoint(const Model& model, const U* lin, const U* dist, const U* scale, const T* R,
                     const T* t, T* residual) {
  T l[5], d[5];
  for (int i = 0; i < 5; ++i) l[i] = T(lin[i]), d[i] = T(dist[i]);
  return model(l, d, R, t, T(scale[0]), residual);
}

// A bar chain functor (pose blocks of sizes PoseDims..., then lin, dist, scale; the functor's
// operator() templated on the poses' scalar T and the inputs' U) as a Ceres cost function:
// forward-mode Jets as AutoDiffCostFunction seeds them (same partials, same order), over every
// block when a Jacobian of an input is asked for, else over the pose blocks only.
template <class Functor, int... PoseDims>
class BarChainCostFunction final : public ceres::SizedCostFunction<2, PoseDims..., 5, 5, 1> {
 public:
  explicit BarChainCostFunction(Functor f) : f_(std::move(f)) {}

  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    if (!jacobians) return call(x, x + kPoseBlocks, residuals);
    if (jacobians[kPoseBlocks] || jacobians[kPoseBlocks + 1] || jacobians[kPoseBlocks + 2])
      return withJets<kPoseSize + 11, true>(x, residuals, jacobians);
    return withJets<kPoseSize, false>(x, residuals, jacobians);
  }

 private:
  static constexpr size_t kPoseBlocks = sizeof...(PoseDims);
  static constexpr int kPoseSize = (PoseDims + ...);
  static constexpr std::array<int, kPoseBlocks + 3> kSizes{PoseDims..., 5, 5, 1};

  template <typename T, typename U>
  bool call(const T* const* pose, const U* const* inputs, T* r) const {
    return [&]<size_t... I>(std::index_sequence<I...>) {
      return f_(pose[I]..., inputs[0], inputs[1], inputs[2], r);
    }
    (std::make_index_sequence<kPoseBlocks>{});
  }

  // Jets of N partials over the first kPoseBlocks (+ 3 with the inputs) blocks.
  template <int N, bool kInputs>
  bool withJets(double const* const* x, double* residuals, double** jacobians) const {
    using Jet = ceres::Jet<double, N>;
    constexpr size_t seeded = kInputs ? kPoseBlocks + 3 : kPoseBlocks;
    std::array<std::array<Jet, 6>, seeded> v;
    std::array<const Jet*, seeded> p;
    for (size_t b = 0, k = 0; b < seeded; ++b) {
      for (size_t i = 0; i < static_cast<size_t>(kSizes[b]); ++i, ++k)
        v[b][i] = Jet(x[b][i], static_cast<int>(k));
      p[b] = v[b].data();
    }
    Jet r[2];
    bool ok = false;
    if constexpr (kInputs)
      ok = call(p.data(), p.data() + kPoseBlocks, r);
    else
      ok = call(p.data(), x + kPoseBlocks, r);
    if (!ok) return false;
    residuals[0] = r[0].a, residuals[1] = r[1].a;
    for (size_t b = 0, col = 0; b < seeded; col += static_cast<size_t>(kSizes[b]), ++b)
      if (jacobians[b])
        for (size_t o = 0, n = static_cast<size_t>(kSizes[b]); o < 2; ++o)
          for (size_t i = 0; i < n; ++i)
            jacobians[b][o * n + i] = r[o].v[static_cast<Eigen::Index>(col + i)];
    return true;
  }

  Functor f_;
};

// Base camera: T_cam_bar = T_base_bar (blocks bar5, roll, lin, dist, scale).
template <class Model>
struct BarBaseCost {
  Model model;
  template <typename T, typename U>
  bool operator()(const T* bar5, const T* roll, const U* lin, const U* dist, const U* scale,
                  T* r) const {
    T R[9];
    barFrame(bar5, roll, R);
    return predictBarPoint(model, lin, dist, scale, R, bar5, r);  // t = P_f
  }
  static ceres::CostFunction* Create(const Model& model) {
    return new BarChainCostFunction<BarBaseCost, 5, 1>(BarBaseCost{model});
  }
};

// Other camera: T_cam_bar = T_base_cam⁻¹ T_base_bar (blocks base_cam6, bar5, roll, lin, dist,
// scale).
template <class Model>
struct BarCameraCost {
  Model model;
  template <typename T, typename U>
  bool operator()(const T* base_cam6, const T* bar5, const T* roll, const U* lin, const U* dist,
                  const U* scale, T* r) const {
    T Rbc[9], tbc[3], R[9], t[3];
    pose6ToRt(base_cam6, Rbc, tbc);
    cameraFromBar(Rbc, tbc, bar5, roll, R, t);
    return predictBarPoint(model, lin, dist, scale, R, t, r);
  }
  static ceres::CostFunction* Create(const Model& model) {
    return new BarChainCostFunction<BarCameraCost, 6, 5, 1>(BarCameraCost{model});
  }
};

// The measurement model of a residual: the paper's projected centre, or the disc's area
// centroid with its rim derivatives in closed form (8 rim samples) or, the pre-issue-23 path
// kept for A/B, on Ceres' Jets through discImageCentroid (16 samples).
enum class BarModel { Point, DiscFast, DiscJets };

// Chain<Model>::Create(model, args...) for a BarModel (makeReprojectionCost's role).
template <template <class> class Chain, class... Args>
ceres::CostFunction* barCost(BarModel m, const CirclePoint& p, const Args&... chain_args) {
  switch (m) {
    case BarModel::DiscFast:
      return Chain<DiscCentroidFast>::Create(DiscCentroidFast{p}, chain_args...);
    case BarModel::DiscJets:
      return Chain<DiscCentroidReprojection>::Create(DiscCentroidReprojection{p}, chain_args...);
    case BarModel::Point:
      break;
  }
  return Chain<PointReprojection>::Create(PointReprojection{p}, chain_args...);
}

// The residual (px) of one bar point through either chain in plain doubles (cam6 null: the base
// camera), the inputs K at scale 1. Observed (0, 0): the prediction.
inline Eigen::Vector2d barResidual(BarModel m, const CirclePoint& p, const FixedIntrinsics& K,
                                   const double* cam6, const double* bar5, const double* roll) {
  Eigen::Vector2d r;
  const double scale = 1;
  auto eval = [&](auto model) {
    using Model = decltype(model);
    if (cam6)
      BarCameraCost<Model>{model}(cam6, bar5, roll, K.lin.data(), K.dist.data(), &scale, r.data());
    else
      BarBaseCost<Model>{model}(bar5, roll, K.lin.data(), K.dist.data(), &scale, r.data());
  };
  switch (m) {
    case BarModel::DiscFast:
      eval(DiscCentroidFast{p});
      break;
    case BarModel::DiscJets:
      eval(DiscCentroidReprojection{p});
      break;
    case BarModel::Point:
      eval(PointReprojection{p});
  }
  return r;
}

}  // namespace spancal
