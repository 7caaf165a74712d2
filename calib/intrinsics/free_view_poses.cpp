#include "calib/intrinsics/free_view_poses.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace spancal {

bool plateInImage(const CameraIntrinsics& K, const CircleGridTarget& target, const Pose& T,
                  double margin_px) {
  for (const auto& c : target.circles()) {
    const double r = c.diameter_mm / 2;
    for (const Eigen::Vector3d& d : {Eigen::Vector3d(r, 0, 0), Eigen::Vector3d(-r, 0, 0),
                                     Eigen::Vector3d(0, r, 0), Eigen::Vector3d(0, -r, 0)}) {
      const Eigen::Vector3d p = T * (c.centre_target + d);
      if (p.z() <= 0 || !K.inImage(K.project(p), margin_px)) return false;
    }
  }
  return true;
}

FreeViewStep freeViewStep(int k) {
  // Corners, edges' middles, centre: where the image's distortion and principal point show.
  static const int cells[9][2] = {{-1, -1}, {1, -1}, {1, 1},  {-1, 1}, {0, -1},
                                  {1, 0},   {0, 1},  {-1, 0}, {0, 0}};
  static const double distance[3] = {1.0, 0.8, 1.25};
  const int* cell = cells[k % 9];
  return {cell[0], cell[1], std::fmod(k * 135.0, 360.0), distance[(k / 9 + k) % 3]};
}

namespace {

// The angle between the plate's normal and the ray to its centre (the guidance's obliquity).
double obliquityDeg(const Pose& T, const Eigen::Vector3d& centre) {
  const Eigen::Vector3d normal = T.linear().col(2);
  const Eigen::Vector3d ray = (T * centre).normalized();
  return std::acos(std::min(1.0, std::abs(normal.dot(ray)))) * 180 / M_PI;
}

}  // namespace

std::vector<Pose> freeViewPoses(const CameraIntrinsics& K, const CircleGridTarget& target, int n,
                                const FreeViewPoseOptions& o) {
  if (n < 0) throw std::invalid_argument("freeViewPoses: n < 0");
  // The circles' extent on the plate and its centre (the target frame's origin is a corner).
  Eigen::Vector3d lo = target.circles().front().centre_target, hi = lo;
  for (const auto& c : target.circles()) {
    lo = lo.cwiseMin(c.centre_target - Eigen::Vector3d::Constant(c.diameter_mm / 2));
    hi = hi.cwiseMax(c.centre_target + Eigen::Vector3d::Constant(c.diameter_mm / 2));
  }
  const Eigen::Vector3d centre = (lo + hi) / 2;
  const double extent = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  const double f = (K.fx + K.fy) / 2;
  const double d0 = f * extent / (o.fill * std::min(K.width, K.height));
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> jitter(-1, 1);
  std::vector<Pose> poses;
  for (int k = 0; k < n; ++k) {
    const FreeViewStep step = freeViewStep(k);
    const double phi = step.tilt_axis_deg * M_PI / 180;
    const double tilt_deg = o.min_tilt_deg + (o.max_tilt_deg - o.min_tilt_deg) *
                                                 (0.5 + 0.5 * std::sin(1.7 * k + jitter(rng)));
    const Eigen::Vector3d axis(std::cos(phi), std::sin(phi), 0);
    // The tilt's sense that turns the plate towards the camera where the other would pass the
    // guidance's obliquity limit (an operator facing the plate to the camera does the same).
    const auto tilted = [&](double deg) {
      return Eigen::AngleAxisd(deg * M_PI / 180, axis).toRotationMatrix();
    };
    Eigen::Matrix3d R = tilted(tilt_deg);
    double d = d0 * step.distance_factor * (1 + 0.05 * jitter(rng));
    double reach = o.reach;
    Pose T = Pose::Identity();
    for (int attempt = 0; attempt < 60; ++attempt) {
      const Eigen::Vector2d px(K.cx + step.cell_x * reach * K.width / 2,
                               K.cy + step.cell_y * reach * K.height / 2);
      const Eigen::Vector3d ray((px.x() - K.cx) / K.fx, (px.y() - K.cy) / K.fy, 1);
      T.linear() = R;
      T.translation() = d * ray - R * centre;
      if (obliquityDeg(T, centre) > o.max_obliquity_deg) {
        R = tilted(-tilt_deg);
        T.linear() = R;
        T.translation() = d * ray - R * centre;
      }
      if (obliquityDeg(T, centre) <= o.max_obliquity_deg && plateInImage(K, target, T, o.margin_px))
        break;
      // Towards the centre first (keeps the distance spread), then farther away.
      if (reach > 0.15)
        reach *= 0.9;
      else
        d *= 1.05;
    }
    poses.push_back(T);
  }
  return poses;
}

}  // namespace spancal
