#pragma once
// Cost functors for circle-centre reprojection (Ceres autodiff), as small value types.
//
// A *measurement model* predicts the pixel of one target circle from T_cam_target = (R, t):
//   PointReprojection        — the projected circle centre (the papers' model, Wu et al. 2018
//                              eq. 2 with distortion);
//   DiscCentroidReprojection — the image area centroid of the disc (disc_projection.hpp), which
//                              is what a blob detector measures: the perspective-bias correction.
// A *pose chain* functor turns parameter blocks into (R, t) and calls the model:
//   ViewPoseCost<Model>   — block T_cam_target (per-camera pose refinement, method R step 1);
//   RodCameraCost<Model>  — blocks T_base_cam, T_base_rod (joint adjustment, non-base camera);
//   RodBaseCost<Model>    — block T_base_rod (joint adjustment, base camera: T_base_cam = I).
// Residual = predicted − observed, px. Intrinsics are fixed (known, as in both papers).
#include <ceres/autodiff_cost_function.h>

#include <array>

#include "calib/core/camera.hpp"
#include "calib/geometry/disc_projection.hpp"
#include "calib/optim/observation.hpp"
#include "calib/optim/pose_math.hpp"

namespace spancal {

struct PointReprojection {
  std::array<double, 5> lin{}, dist{};
  double X = 0, Y = 0;  // circle centre on the target plane, mm
  double u = 0, v = 0;  // observed, px

  template <typename T>
  bool operator()(const T* R, const T* t, T* residual) const {
    T l[5], d[5], px[2];
    for (int i = 0; i < 5; ++i) {
      l[i] = T(lin[static_cast<size_t>(i)]);
      d[i] = T(dist[static_cast<size_t>(i)]);
    }
    projectTargetPoint(l, d, R, t, T(X), T(Y), px);
    residual[0] = px[0] - u;
    residual[1] = px[1] - v;
    return true;
  }
};

struct DiscCentroidReprojection {
  std::array<double, 5> lin{}, dist{};
  double X = 0, Y = 0, diameter = 0;  // mm
  double u = 0, v = 0;                // observed, px
  int rim_samples = kDefaultRimSamples;

  template <typename T>
  bool operator()(const T* R, const T* t, T* residual) const {
    T l[5], d[5], px[2];
    for (int i = 0; i < 5; ++i) {
      l[i] = T(lin[static_cast<size_t>(i)]);
      d[i] = T(dist[static_cast<size_t>(i)]);
    }
    discImageCentroid(l, d, R, t, T(X), T(Y), T(diameter), px, rim_samples);
    residual[0] = px[0] - u;
    residual[1] = px[1] - v;
    return true;
  }
};

template <class Model>
struct ViewPoseCost {
  Model model;
  template <typename T>
  bool operator()(const T* cam_target6, T* residual) const {
    T R[9], t[3];
    pose6ToRt(cam_target6, R, t);
    return model(R, t, residual);
  }
};

template <class Model>
struct RodCameraCost {
  Model model;
  std::array<double, 3> s{};  // target origin in the rod frame: offset_g * direction, mm
  template <typename T>
  bool operator()(const T* base_cam6, const T* base_rod6, T* residual) const {
    T R[9], t[3];
    camTargetFromRod(base_cam6, base_rod6, s.data(), R, t);
    return model(R, t, residual);
  }
};

template <class Model>
struct RodBaseCost {
  Model model;
  std::array<double, 3> s{};
  template <typename T>
  bool operator()(const T* base_rod6, T* residual) const {
    T R[9], t[3];
    baseTargetFromRod(base_rod6, s.data(), R, t);
    return model(R, t, residual);
  }
};

// Fills a model of either kind from a camera, a circle and its observation.
template <class Model>
Model makeModel(const CameraIntrinsics& cam, double X, double Y, double diameter,
                const Eigen::Vector2d& observed) {
  Model m;
  m.lin = cam.linearArray();
  m.dist = cam.dist.asArray();
  m.X = X;
  m.Y = Y;
  if constexpr (requires { m.diameter; }) m.diameter = diameter;
  m.u = observed.x();
  m.v = observed.y();
  return m;
}

}  // namespace spancal
