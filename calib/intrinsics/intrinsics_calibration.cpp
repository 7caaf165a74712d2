#include "calib/intrinsics/intrinsics_calibration.hpp"

#include <ceres/ceres.h>

#include <cmath>
#include <opencv2/calib3d.hpp>

#include "calib/core/error.hpp"
#include "calib/geometry/disc_projection.hpp"
#include "calib/optim/pose_math.hpp"

namespace spancal {

namespace {

// Residual of one circle with the intrinsics as unknowns: [fx fy cx cy skew], [k1 k2 p1 p2 k3].
struct IntrinsicsCost {
  CentreModel model = CentreModel::AreaCentroid;
  double X = 0, Y = 0, diameter = 0, u = 0, v = 0;

  template <typename T>
  bool operator()(const T* lin, const T* dist, const T* cam_target6, T* residual) const {
    T R[9], t[3], px[2];
    pose6ToRt(cam_target6, R, t);
    if (model == CentreModel::AreaCentroid) {
      discImageCentroid(lin, dist, R, t, T(X), T(Y), T(diameter), px);
    } else {
      T p[3] = {T(X), T(Y), T(0)}, pc[3];
      rigidTransform(R, t, p, pc);
      projectToPixel(lin, dist, pc, px);
    }
    residual[0] = px[0] - u;
    residual[1] = px[1] - v;
    return true;
  }
};

}  // namespace

IntrinsicsCalibration calibrateIntrinsics(const CircleGridTarget& target,
                                          const std::vector<CircleObservations>& views,
                                          int image_width, int image_height,
                                          const IntrinsicsOptions& o) {
  if (static_cast<int>(views.size()) < o.min_views)
    throw InputError("intrinsics: " + std::to_string(views.size()) + " views given, at least " +
                     std::to_string(o.min_views) + " are needed (different target attitudes)");
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (size_t k = 0; k < views.size(); ++k) {
    if (views[k].size() < 6)
      throw InputError("intrinsics: view " + std::to_string(k) + " has " +
                       std::to_string(views[k].size()) + " circles, at least 6 are needed");
    std::vector<cv::Point3f> obj;
    std::vector<cv::Point2f> img;
    for (const auto& c : views[k]) {
      if (c.id < 0 || c.id >= target.size())
        throw InputError("intrinsics: view " + std::to_string(k) + ": unknown circle id " +
                         std::to_string(c.id));
      const auto& p = target.circle(c.id).centre_target;
      obj.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.f);
      img.emplace_back(static_cast<float>(c.centre_px.x()), static_cast<float>(c.centre_px.y()));
    }
    object.push_back(obj);
    image.push_back(img);
  }

  cv::Mat K, D;
  std::vector<cv::Mat> rvecs, tvecs;
  int flags = 0;
  if (o.fix_k3) flags |= cv::CALIB_FIX_K3;
  cv::calibrateCamera(object, image, cv::Size(image_width, image_height), K, D, rvecs, tvecs,
                      flags);
  IntrinsicsCalibration out;
  CameraIntrinsics& init = out.opencv_initial;
  init.fx = K.at<double>(0, 0);
  init.fy = K.at<double>(1, 1);
  init.cx = K.at<double>(0, 2);
  init.cy = K.at<double>(1, 2);
  init.dist = {D.at<double>(0), D.at<double>(1), D.at<double>(2), D.at<double>(3),
               D.total() > 4 ? D.at<double>(4) : 0.0};
  init.width = image_width;
  init.height = image_height;

  std::array<double, 5> lin = init.linearArray();
  std::array<double, 5> dist = init.dist.asArray();
  std::vector<Pose6> poses(views.size());
  ceres::Problem problem;
  for (size_t k = 0; k < views.size(); ++k) {
    for (int i = 0; i < 3; ++i) {
      poses[k][static_cast<size_t>(i)] = rvecs[k].at<double>(i);
      poses[k][static_cast<size_t>(i) + 3] = tvecs[k].at<double>(i);
    }
    for (const auto& c : views[k]) {
      const auto& circle = target.circle(c.id);
      auto* cost = new ceres::AutoDiffCostFunction<IntrinsicsCost, 2, 5, 5, 6>(
          new IntrinsicsCost{o.centre_model, circle.centre_target.x(), circle.centre_target.y(),
                             circle.diameter_mm, c.centre_px.x(), c.centre_px.y()});
      problem.AddResidualBlock(cost, nullptr, lin.data(), dist.data(), poses[k].data());
    }
  }
  if (o.fix_skew) problem.SetManifold(lin.data(), new ceres::SubsetManifold(5, {4}));
  if (o.fix_k3) problem.SetManifold(dist.data(), new ceres::SubsetManifold(5, {4}));
  ceres::Solver::Options so;
  so.max_num_iterations = o.max_iterations;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable())
    throw SolveError("intrinsics: the adjustment did not converge: " + summary.message);

  out.intrinsics = init;
  out.intrinsics.fx = lin[0];
  out.intrinsics.fy = lin[1];
  out.intrinsics.cx = lin[2];
  out.intrinsics.cy = lin[3];
  out.intrinsics.skew = lin[4];
  out.intrinsics.dist = Distortion::fromArray(dist.data());
  out.intrinsics.validate("intrinsics calibration result");

  double ssr = 0;
  int n_total = 0;
  for (size_t k = 0; k < views.size(); ++k) {
    IntrinsicsViewResult vr;
    vr.view = static_cast<int>(k);
    vr.T_cam_target = poseFromPose6(poses[k]);
    double view_ssr = 0;
    for (const auto& c : views[k]) {
      const auto& circle = target.circle(c.id);
      const IntrinsicsCost cost{o.centre_model,           circle.centre_target.x(),
                                circle.centre_target.y(), circle.diameter_mm,
                                c.centre_px.x(),          c.centre_px.y()};
      double r[2];
      cost(lin.data(), dist.data(), poses[k].data(), r);
      view_ssr += r[0] * r[0] + r[1] * r[1];
    }
    vr.points = static_cast<int>(views[k].size());
    vr.rms_px = std::sqrt(view_ssr / vr.points);
    ssr += view_ssr;
    n_total += vr.points;
    out.views.push_back(vr);
  }
  out.rms_px = std::sqrt(ssr / n_total);

  const int params = (o.fix_skew ? 4 : 5) + (o.fix_k3 ? 4 : 5) + 6 * static_cast<int>(views.size());
  const int dof = 2 * n_total - params;
  ceres::Covariance::Options co;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{lin.data(), lin.data()},
                                                                 {dist.data(), dist.data()}};
  if (dof > 0 && cov.Compute(blocks, &problem)) {
    const double s2 = ssr / dof;
    double cl[25], cd[25];
    cov.GetCovarianceBlock(lin.data(), lin.data(), cl);
    cov.GetCovarianceBlock(dist.data(), dist.data(), cd);
    for (int i = 0; i < 5; ++i) {
      out.sigma[static_cast<size_t>(i)] = std::sqrt(std::max(0.0, cl[i * 6] * s2));
      out.sigma[static_cast<size_t>(i) + 5] = std::sqrt(std::max(0.0, cd[i * 6] * s2));
    }
  }
  return out;
}

}  // namespace spancal
