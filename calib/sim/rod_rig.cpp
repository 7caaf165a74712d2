#include "calib/sim/rod_rig.hpp"

#include <cmath>
#include <random>

#include "calib/core/error.hpp"

namespace spancal {

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

Pose poseFromRt(const double R[9], const Eigen::Vector3d& t) {
  Eigen::Matrix3d m;
  m << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
  // The printed matrices carry 6 digits: re-orthonormalise.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Pose T = Pose::Identity();
  T.linear() = svd.matrixU() * svd.matrixV().transpose();
  T.translation() = t;
  return T;
}

// Wu et al. 2018 eq. (7) and (8): the target poses in camera 1 and camera 2.
Pose wuView(int index) {
  static const double R1[9] = {0.998559, -0.050244, -0.018862, 0.051312, 0.996807,
                               0.061178, 0.014728,  -0.062058, 0.997949};
  static const double R2[9] = {0.993216, 0.019574,  0.114624,  -0.022938, 0.999342,
                               0.028099, -0.113999, -0.030537, 0.993011};
  return index == 0 ? poseFromRt(R1, {-36.182964, -69.930122, 852.774170})
                    : poseFromRt(R2, {-36.864429, -18.533442, 857.684631});
}

Eigen::Vector3d randomAxis(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Vector3d a(n(rng), n(rng), n(rng));
  return a.normalized();
}

double uniform(std::mt19937_64& rng, double half_width) {
  return std::uniform_real_distribution<double>(-half_width, half_width)(rng);
}

double visibleFraction(const CameraIntrinsics& cam, const Pose& T_cam_target,
                       const CircleGridTarget& target) {
  int visible = 0;
  for (const auto& c : target.circles()) {
    bool ok = true;
    const double r = c.diameter_mm / 2;
    for (int k = 0; k < 8 && ok; ++k) {
      const double a = k * 2 * 3.14159265358979323846 / 8;
      const Eigen::Vector3d p =
          T_cam_target * (c.centre_target + Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0));
      ok = p.z() > 0 && cam.inImage(cam.project(p), 3.0);
    }
    visible += ok;
  }
  return static_cast<double>(visible) / target.size();
}

}  // namespace

CameraIntrinsics wuCamera(int index) {
  CameraIntrinsics c;
  c.width = 1282;
  c.height = 1026;
  if (index % 2 == 0) {
    c.fx = 1601.632;
    c.fy = 1601.947;
    c.cx = 622.954;
    c.cy = 541.844;
    c.dist.k1 = -0.07064;
    c.dist.p1 = 0.00813;
  } else {
    c.fx = 1605.286;
    c.fy = 1605.115;
    c.cx = 635.909;
    c.cy = 524.713;
    c.dist.k1 = -0.07848;
    c.dist.p1 = 0.00838;
  }
  return c;
}

Pose RodRig::T_cam_target(int camera, int placement) const {
  const Pose T_rod_target = Pose(Eigen::Translation3d(
      group_offsets_mm[static_cast<size_t>(camera)] * Eigen::Vector3d::UnitX()));
  return T_base_cam[static_cast<size_t>(camera)].inverse() *
         T_base_rod[static_cast<size_t>(placement)] * T_rod_target;
}

RodRig simulateRodRig(const RodRigOptions& o) {
  if (o.cameras < 2) throw InputError("rod rig: at least 2 cameras are needed");
  if (o.placements < 1) throw InputError("rod rig: at least 1 placement is needed");
  const CircleGridTarget target(o.target);
  std::mt19937_64 rng(o.seed);

  RodRig rig;
  rig.target = o.target;
  const Pose T_base_rod0 = wuView(0);
  for (int k = 0; k < o.cameras; ++k) {
    rig.camera_names.push_back("cam" + std::to_string(k + 1));
    rig.intrinsics.push_back(wuCamera(k));
    rig.group_offsets_mm.push_back(k * o.rod_spacing_mm);
    Pose view = k == 0 ? wuView(0) : wuView(1);
    if (k > 0) {
      // Jitter the nominal view so that seeds give different rigs (the base camera's view
      // is the rod's nominal pose and stays as printed).
      view =
          makePose(randomAxis(rng) * uniform(rng, o.view_jitter_deg) * kDeg,
                   Eigen::Vector3d(uniform(rng, o.view_jitter_mm), uniform(rng, o.view_jitter_mm),
                                   uniform(rng, o.view_jitter_mm))) *
          view;
    }
    const Pose T_rod_target =
        Pose(Eigen::Translation3d(k * o.rod_spacing_mm * Eigen::Vector3d::UnitX()));
    rig.T_base_cam.push_back(k == 0 ? Pose::Identity()
                                    : T_base_rod0 * T_rod_target * view.inverse());
  }

  const double middle_mm = (o.cameras - 1) * o.rod_spacing_mm / 2;
  for (int p = 0; p < o.placements; ++p) {
    bool found = false;
    for (int attempt = 0; attempt < 500 && !found; ++attempt) {
      Pose T_base_rod = T_base_rod0;
      if (p > 0) {
        // Roll about the rod axis (rod frame X), then yaw/pitch about the rod's middle.
        const Pose roll = makePose(Eigen::Vector3d::UnitX() * uniform(rng, o.roll_max_deg) * kDeg,
                                   Eigen::Vector3d::Zero());
        const Eigen::Vector3d mid(middle_mm, 0, 0);
        const Eigen::Vector3d tilt_axis(0, uniform(rng, 1.0), uniform(rng, 1.0));
        const Pose tilt = Pose(Eigen::Translation3d(mid)) *
                          makePose(tilt_axis.normalized() * uniform(rng, o.tilt_max_deg) * kDeg,
                                   Eigen::Vector3d::Zero()) *
                          Pose(Eigen::Translation3d(-mid));
        const Eigen::Vector3d shift(0, uniform(rng, o.shift_max_mm), uniform(rng, o.shift_max_mm));
        T_base_rod = T_base_rod0 * Pose(Eigen::Translation3d(shift)) * tilt * roll;
      }
      found = true;
      for (int k = 0; k < o.cameras && found; ++k) {
        const Pose T_cam_target =
            rig.T_base_cam[static_cast<size_t>(k)].inverse() * T_base_rod *
            Pose(Eigen::Translation3d(rig.group_offsets_mm[static_cast<size_t>(k)] *
                                      Eigen::Vector3d::UnitX()));
        found = visibleFraction(rig.intrinsics[static_cast<size_t>(k)], T_cam_target, target) >=
                o.min_visible_fraction;
      }
      if (found) rig.T_base_rod.push_back(T_base_rod);
    }
    if (!found)
      throw InputError("rod rig: no attitude for placement " + std::to_string(p) +
                       " keeps the target in view of every camera; lower roll/tilt/shift");
  }
  return rig;
}

}  // namespace spancal
