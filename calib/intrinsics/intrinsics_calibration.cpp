#include "calib/intrinsics/intrinsics_calibration.hpp"

#include <ceres/ceres.h>

#include <cmath>
#include <opencv2/calib3d.hpp>

#include "calib/core/error.hpp"
#include "calib/geometry/disc_projection.hpp"
#include "calib/optim/covariance.hpp"
#include "calib/optim/reprojection_costs.hpp"
#include "calib/optim/solver_options.hpp"

namespace spancal {

namespace {

// Residual of one circle with the intrinsics as unknowns (reprojection_costs.hpp), px.
Eigen::Vector2d circleResidual(CentreModel model, const CirclePoint& p, const double* lin,
                               const double* dist, const double* cam_target6) {
  Eigen::Vector2d r;
  if (model == CentreModel::AreaCentroid)
    IntrinsicsViewCost<DiscCentroidReprojection>{{p}}(lin, dist, cam_target6, r.data());
  else
    IntrinsicsViewCost<PointReprojection>{{p}}(lin, dist, cam_target6, r.data());
  return r;
}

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
      ceres::CostFunction* cost = makeReprojectionCost<IntrinsicsViewCost>(
          o.centre_model, circlePoint(circle.centre_target.x(), circle.centre_target.y(),
                                      circle.diameter_mm, c.centre_px));
      problem.AddResidualBlock(cost, nullptr, lin.data(), dist.data(), poses[k].data());
    }
  }
  if (o.fix_skew) problem.SetManifold(lin.data(), new ceres::SubsetManifold(5, {4}));
  if (o.fix_k3) problem.SetManifold(dist.data(), new ceres::SubsetManifold(5, {4}));
  const ceres::Solver::Options so = jointAdjustment(o.max_iterations).solverOptions();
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
      const Eigen::Vector2d r =
          circleResidual(o.centre_model,
                         circlePoint(circle.centre_target.x(), circle.centre_target.y(),
                                     circle.diameter_mm, c.centre_px),
                         lin.data(), dist.data(), poses[k].data());
      view_ssr += r.squaredNorm();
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
  if (dof > 0) {
    CovarianceRequest req;
    req.blocks = {lin.data(), dist.data()};
    const CovarianceResult cov = normalEquationCovariance(problem, req, "intrinsics calibration");
    const double s2 = ssr / dof;
    out.covariance = cov.covariance * s2;  // fx fy cx cy skew k1 k2 p1 p2 k3
    for (size_t i = 0; i < 10; ++i)
      out.sigma[i] =
          std::sqrt(std::max(0.0, out.covariance(static_cast<int>(i), static_cast<int>(i))));
  }
  return out;
}

}  // namespace spancal
