#pragma once
// Cost functors for circle-centre reprojection (Ceres autodiff), written as Ceres' examples
// write them: small value types with a static Create() that returns the cost function.
//
// A *measurement model* predicts the pixel of one target circle from the intrinsics
// (lin = fx fy cx cy skew, dist = k1 k2 p1 p2 k3), T_cam_target = (R row-major, t) and the
// target's scale (1 = as specified; the plate's pitch and diameters scale with it):
//   PointReprojection        — the projected circle centre (the papers' model, Wu et al. 2018
//                              eq. 2 with distortion);
//   DiscCentroidReprojection — the image area centroid of the disc (disc_projection.hpp), which
//                              is what a blob detector measures: the perspective-bias correction.
// A *pose chain* functor turns parameter blocks into those inputs and calls the model:
//   ViewPoseCost<Model>   — block T_cam_target; intrinsics and scale held in the functor
//                           (per-view pose, method R step 1);
//   RodCameraCost<Model>  — blocks T_base_cam, T_base_rod, lin, dist, the group's offset along
//                           the rod (mm) and the plate scale (joint adjustment, non-base camera);
//   RodBaseCost<Model>    — the same without T_base_cam (base camera: T_base_cam = I);
//   IntrinsicsViewCost<Model> — blocks lin, dist, T_cam_target (intrinsics calibration).
// Which blocks are estimated is the problem's configuration (SetParameterBlockConstant,
// SubsetManifold), not the functor's: the joint adjustment with fixed intrinsics and the one
// refining them share one cost. Method L's chains (the bar's eq. 7) are in calib/line/bar_costs.hpp
// and use the same models. makeReprojectionCost() picks the model for a CentreModel: the one way to
// add a reprojection residual. Residual = predicted − observed, px.
#include <ceres/autodiff_cost_function.h>

#include <Eigen/Core>
#include <array>

#include "calib/core/camera.hpp"
#include "calib/geometry/disc_projection.hpp"
#include "calib/optim/observation.hpp"
#include "calib/optim/pose_math.hpp"

namespace spancal {

// One observed circle as the models see it: centre (X, Y) on the target plane Z = 0 and
// diameter, mm, at scale 1; the measured centre, px.
struct CirclePoint {
  double X = 0, Y = 0, diameter = 0;
  double u = 0, v = 0;
};

struct PointReprojection {
  CirclePoint c;

  template <typename T>
  bool operator()(const T* lin, const T* dist, const T* R, const T* t, const T& scale,
                  T* residual) const {
    T px[2];
    projectTargetPoint(lin, dist, R, t, scale * c.X, scale * c.Y, px);
    residual[0] = px[0] - c.u;
    residual[1] = px[1] - c.v;
    return true;
  }
};

struct DiscCentroidReprojection {
  CirclePoint c;
  int rim_samples = kDefaultRimSamples;

  template <typename T>
  bool operator()(const T* lin, const T* dist, const T* R, const T* t, const T& scale,
                  T* residual) const {
    T px[2];
    discImageCentroid(lin, dist, R, t, scale * c.X, scale * c.Y, scale * c.diameter, px,
                      rim_samples);
    residual[0] = px[0] - c.u;
    residual[1] = px[1] - c.v;
    return true;
  }
};

// Intrinsics a chain holds as constants (converted to the functor's scalar type).
struct FixedIntrinsics {
  std::array<double, 5> lin{}, dist{};
  static FixedIntrinsics of(const CameraIntrinsics& cam) {
    return {cam.linearArray(), cam.dist.asArray()};
  }
  template <typename T>
  void get(T* l, T* d) const {
    for (size_t i = 0; i < 5; ++i) l[i] = T(lin[i]), d[i] = T(dist[i]);
  }
};

template <class Model>
struct ViewPoseCost {
  Model model;
  FixedIntrinsics K;
  double scale = 1;

  template <typename T>
  bool operator()(const T* cam_target6, T* residual) const {
    T R[9], t[3], l[5], d[5];
    pose6ToRt(cam_target6, R, t);
    K.get(l, d);
    return model(l, d, R, t, T(scale), residual);
  }
  static ceres::CostFunction* Create(const Model& model, const FixedIntrinsics& K,
                                     double scale = 1) {
    return new ceres::AutoDiffCostFunction<ViewPoseCost, 2, 6>(new ViewPoseCost{model, K, scale});
  }
};

template <class Model>
struct RodCameraCost {
  Model model;
  std::array<double, 3> direction{1, 0, 0};  // of the rod, target frame (unit)

  template <typename T>
  bool operator()(const T* base_cam6, const T* base_rod6, const T* lin, const T* dist,
                  const T* offset, const T* scale, T* residual) const {
    const T s[3] = {offset[0] * direction[0], offset[0] * direction[1], offset[0] * direction[2]};
    T R[9], t[3];
    camTargetFromRod(base_cam6, base_rod6, s, R, t);
    return model(lin, dist, R, t, scale[0], residual);
  }
  static ceres::CostFunction* Create(const Model& model, const Eigen::Vector3d& direction) {
    return new ceres::AutoDiffCostFunction<RodCameraCost, 2, 6, 6, 5, 5, 1, 1>(
        new RodCameraCost{model, {direction.x(), direction.y(), direction.z()}});
  }
};

template <class Model>
struct RodBaseCost {
  Model model;
  std::array<double, 3> direction{1, 0, 0};

  template <typename T>
  bool operator()(const T* base_rod6, const T* lin, const T* dist, const T* offset, const T* scale,
                  T* residual) const {
    const T s[3] = {offset[0] * direction[0], offset[0] * direction[1], offset[0] * direction[2]};
    T R[9], t[3];
    baseTargetFromRod(base_rod6, s, R, t);
    return model(lin, dist, R, t, scale[0], residual);
  }
  static ceres::CostFunction* Create(const Model& model, const Eigen::Vector3d& direction) {
    return new ceres::AutoDiffCostFunction<RodBaseCost, 2, 6, 5, 5, 1, 1>(
        new RodBaseCost{model, {direction.x(), direction.y(), direction.z()}});
  }
};

template <class Model>
struct IntrinsicsViewCost {
  Model model;

  template <typename T>
  bool operator()(const T* lin, const T* dist, const T* cam_target6, T* residual) const {
    T R[9], t[3];
    pose6ToRt(cam_target6, R, t);
    return model(lin, dist, R, t, T(1), residual);
  }
  static ceres::CostFunction* Create(const Model& model) {
    return new ceres::AutoDiffCostFunction<IntrinsicsViewCost, 2, 5, 5, 6>(
        new IntrinsicsViewCost{model});
  }
};

// Chain<Model>::Create(model, args...) for the model of `centre`: the one way to add a
// reprojection residual for a centre model and a pose chain.
template <template <class> class Chain, class... Args>
ceres::CostFunction* makeReprojectionCost(CentreModel centre, const CirclePoint& point,
                                          const Args&... chain_args) {
  if (centre == CentreModel::AreaCentroid)
    return Chain<DiscCentroidReprojection>::Create(DiscCentroidReprojection{point}, chain_args...);
  return Chain<PointReprojection>::Create(PointReprojection{point}, chain_args...);
}

// The observed circle `id`-th of a target at scale 1 with its measured centre.
inline CirclePoint circlePoint(double X, double Y, double diameter, const Eigen::Vector2d& px) {
  return {X, Y, diameter, px.x(), px.y()};
}

}  // namespace spancal
