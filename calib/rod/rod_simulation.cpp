#include "calib/rod/rod_simulation.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/SVD>

#include "calib/core/error.hpp"
#include "calib/optim/pose_refinement.hpp"

namespace spancal {
namespace {

constexpr double kDeg = M_PI / 180.0;

Pose poseFromPrinted(const double (&R)[9], const Eigen::Vector3d& t) {
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> m(R);
  // Printed to 6 digits: take the nearest rotation.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(Eigen::Matrix3d(m),
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  Pose T = Pose::Identity();
  T.linear() = svd.matrixU() * svd.matrixV().transpose();
  T.translation() = t;
  return T;
}

// Wu et al. 2018 eq. (7): target 1 in camera 1; eq. (8): target 2 in camera 2.
Pose paperView(int k) {
  const double R1[9] = {0.998559, -0.050244, -0.018862, 0.051312, 0.996807,
                        0.061178, 0.014728,  -0.062058, 0.997949};
  const double R2[9] = {0.993216, 0.019574,  0.114624,  -0.022938, 0.999342,
                        0.028099, -0.113999, -0.030537, 0.993011};
  return k == 0 ? poseFromPrinted(R1, {-36.182964, -69.930122, 852.774170})
                : poseFromPrinted(R2, {-36.864429, -18.533442, 857.684631});
}

bool circleVisible(const CameraIntrinsics& cam, const Pose& T_cam_target, const TargetCircle& c,
                   double margin_px = 2.0) {
  const double r = 0.5 * c.diameter_mm;
  for (int k = 0; k < 16; ++k) {
    const double a = 2 * M_PI * k / 16;
    const Eigen::Vector3d p =
        T_cam_target * (c.centre_target + Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0));
    if (p.z() <= 0 || !cam.inImage(cam.project(p), margin_px)) return false;
  }
  return true;
}

int cameraIndex(const RodInput& in, const std::string& name) {
  for (size_t k = 0; k < in.cameras.size(); ++k)
    if (in.cameras[k].name == name) return static_cast<int>(k);
  throw InputError("rod simulation: unknown camera " + name);
}

Pose camTarget(const RodInput& in, const RodTruth& truth, int cam, int placement, int group) {
  return truth.T_base_cam[static_cast<size_t>(cam)].inverse() * truth.T_base_rod.at(placement) *
         Pose(Eigen::Translation3d(in.rod.offset(group)));
}

}  // namespace

CameraIntrinsics nominalIntrinsics(const CameraIntrinsics& truth, double focal_error) {
  CameraIntrinsics K;
  K.width = truth.width, K.height = truth.height;
  K.fx = K.fy = (1 + focal_error) * truth.fx;
  K.cx = 0.5 * truth.width, K.cy = 0.5 * truth.height;
  return K;
}

CameraIntrinsics paperIntrinsics(int index) {
  CameraIntrinsics c;
  c.width = 1282;
  c.height = 1026;
  if (index % 2 == 0) {
    c.fx = 1601.632, c.fy = 1601.947, c.cx = 622.954, c.cy = 541.844;
    c.dist.k1 = -0.07064, c.dist.p1 = 0.00813;
  } else {
    c.fx = 1605.286, c.fy = 1605.115, c.cx = 635.909, c.cy = 524.713;
    c.dist.k1 = -0.07848, c.dist.p1 = 0.00838;
  }
  return c;
}

RodSimulation simulateRodRig(const RodSimOptions& o) {
  if (o.cameras < 2 || o.placements < 1)
    throw InputError("rod simulation: needs >= 2 cameras and >= 1 placement");
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> U(-1, 1);
  auto axis = [&] { return Eigen::Vector3d(U(rng), U(rng), U(rng)).normalized(); };

  RodSimulation sim;
  RodInput& in = sim.input;
  in.rod.group_offsets_mm.clear();
  for (int k = 0; k < o.cameras; ++k) {
    const std::string name = "cam" + std::to_string(k + 1);
    in.cameras.push_back({name, paperIntrinsics(k)});
    in.rod.group_offsets_mm.push_back(k * o.spacing_mm);
    in.rod.camera_group[name] = k;
  }
  in.base_camera = "cam1";
  const CircleGridTarget target(in.target);

  const Pose T_base_rod0 = paperView(0);
  for (int k = 0; k < o.cameras; ++k) {
    Pose view = paperView(k == 0 ? 0 : 1);
    if (k > 0)
      view = makePose(axis() * o.view_jitter_deg * kDeg * U(rng),
                      Eigen::Vector3d(U(rng), U(rng), U(rng)) * o.view_jitter_mm) *
             view;
    sim.truth.T_base_cam.push_back(
        k == 0 ? Pose::Identity()
               : T_base_rod0 * Pose(Eigen::Translation3d(in.rod.offset(k))) * view.inverse());
  }

  const Eigen::Vector3d middle = 0.5 * in.rod.offset(o.cameras - 1);
  for (int p = 0; p < o.placements; ++p) {
    bool found = false;
    for (int attempt = 0; attempt < 1000 && !found; ++attempt) {
      Pose T = T_base_rod0;
      if (p > 0) {
        const Pose roll = makePose(Eigen::Vector3d::UnitX() * o.roll_max_deg * kDeg * U(rng),
                                   Eigen::Vector3d::Zero());
        const Pose tilt = Pose(Eigen::Translation3d(middle)) *
                          makePose(Eigen::Vector3d(0, U(rng), U(rng)).normalized() *
                                       o.tilt_max_deg * kDeg * U(rng),
                                   Eigen::Vector3d::Zero()) *
                          Pose(Eigen::Translation3d(-middle));
        const Eigen::Vector3d shift(0, U(rng), U(rng));
        T = T_base_rod0 * Pose(Eigen::Translation3d(shift * o.shift_max_mm)) * tilt * roll;
      }
      sim.truth.T_base_rod[p] = T;
      found = true;
      for (int k = 0; k < o.cameras && found; ++k) {
        const Pose Tct = camTarget(in, sim.truth, k, p, k);
        int visible = 0;
        for (const auto& c : target.circles())
          visible += circleVisible(in.cameras[static_cast<size_t>(k)].intrinsics, Tct, c);
        found = visible >= o.min_visible;
      }
    }
    if (!found)
      throw InputError("rod simulation: no rod attitude for placement " + std::to_string(p) +
                       " keeps the target in view of every camera");
    for (int k = 0; k < o.cameras; ++k)
      in.views.push_back({p, in.cameras[static_cast<size_t>(k)].name, k, {}});
  }
  return sim;
}

RodSimulation simulateRodRig(const RodRigSpec& o) {
  if (o.cameras.size() < 2 || o.roll_deg.empty())
    throw InputError("rod simulation: needs >= 2 cameras and >= 1 placement");
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> U(-1, 1);
  RodSimulation sim;
  RodInput& in = sim.input;
  in.target = o.target;
  in.rod.group_offsets_mm = o.group_offsets_mm;
  in.rod.direction_target = o.direction_target.normalized();
  for (const auto& c : o.cameras) {
    in.cameras.push_back({c.name, c.intrinsics});
    in.rod.camera_group[c.name] = c.group;
  }
  in.base_camera = o.cameras.front().name;
  const CircleGridTarget target(in.target);
  const int min_visible = o.min_visible > 0 ? o.min_visible : target.size();
  auto view = [](const RodRigCameraSpec& c) {
    return makePose(c.view_rotation_deg * kDeg,
                    Eigen::Vector3d(c.offset_mm.x(), c.offset_mm.y(), c.distance_mm));
  };
  // T_cam_target = T_cam_base · T_base_rod · Trans(offset): the base camera's view fixes the
  // rod's nominal attitude, every other camera is placed to see its own view of its group.
  const Pose T_base_rod0 =
      view(o.cameras.front()) * Pose(Eigen::Translation3d(-in.rod.offset(o.cameras.front().group)));
  for (const auto& c : o.cameras)
    sim.truth.T_base_cam.push_back(
        T_base_rod0 * Pose(Eigen::Translation3d(in.rod.offset(c.group))) * view(c).inverse());
  double lo = o.group_offsets_mm.front(), hi = lo;
  for (double g : o.group_offsets_mm) lo = std::min(lo, g), hi = std::max(hi, g);
  const Eigen::Vector3d middle = 0.5 * (lo + hi) * in.rod.direction_target;
  for (int p = 0; p < static_cast<int>(o.roll_deg.size()); ++p) {
    const Pose roll = makePose(in.rod.direction_target * o.roll_deg[static_cast<size_t>(p)] * kDeg,
                               Eigen::Vector3d::Zero());
    bool found = false;
    for (int attempt = 0; attempt < 1000 && !found; ++attempt) {
      Pose T = T_base_rod0 * roll;
      if (p > 0) {
        const Eigen::Vector3d axis = Eigen::Vector3d(U(rng), U(rng), U(rng)).normalized();
        const Pose tilt = Pose(Eigen::Translation3d(middle)) *
                          makePose(axis * o.tilt_max_deg * kDeg * U(rng), Eigen::Vector3d::Zero()) *
                          Pose(Eigen::Translation3d(-middle));
        const Eigen::Vector3d shift(U(rng), U(rng), U(rng));
        T = T_base_rod0 * Pose(Eigen::Translation3d(shift * o.shift_max_mm)) * tilt * roll;
      }
      sim.truth.T_base_rod[p] = T;
      found = true;
      for (size_t k = 0; k < o.cameras.size() && found; ++k) {
        const Pose Tct = camTarget(in, sim.truth, static_cast<int>(k), p, o.cameras[k].group);
        int visible = 0;
        for (const auto& c : target.circles())
          visible += circleVisible(in.cameras[k].intrinsics, Tct, c);
        found = visible >= min_visible;
      }
    }
    if (!found)
      throw InputError("rod simulation: placement " + std::to_string(p + 1) +
                       " cannot keep the target in view of every camera");
    for (const auto& c : o.cameras) in.views.push_back({p, c.name, c.group, {}});
  }
  return sim;
}

void simulateRodObservations(RodInput& in, const RodTruth& truth, CentreModel model,
                             double noise_px, uint64_t noise_seed) {
  const CircleGridTarget target(in.target);
  std::mt19937_64 rng(noise_seed);
  std::normal_distribution<double> N(0, 1);
  for (auto& v : in.views) {
    int cam = -1;
    for (size_t k = 0; k < in.cameras.size(); ++k)
      if (in.cameras[k].name == v.camera) cam = static_cast<int>(k);
    if (cam < 0) throw InputError("rod simulation: unknown camera " + v.camera);
    const int group = v.group >= 0 ? v.group : in.rod.camera_group.at(v.camera);
    const CameraIntrinsics& K = in.cameras[static_cast<size_t>(cam)].intrinsics;
    const Pose T = camTarget(in, truth, cam, v.placement, group);
    v.circles.clear();
    for (const auto& c : target.circles())
      if (circleVisible(K, T, c))
        v.circles.push_back({c.id, predictCircleCentre(K, c, T, model) +
                                       noise_px * Eigen::Vector2d(N(rng), N(rng))});
  }
  if (truth.T_cam_target_free.size() != in.free_views.size())
    throw InputError("rod simulation: " + std::to_string(in.free_views.size()) +
                     " free views, but the truth has " +
                     std::to_string(truth.T_cam_target_free.size()) + " poses of them");
  for (size_t fi = 0; fi < in.free_views.size(); ++fi) {
    FreeView& f = in.free_views[fi];
    f.circles.clear();
    for (const auto& c : target.circles()) {
      const CameraIntrinsics& K =
          in.cameras[static_cast<size_t>(cameraIndex(in, f.camera))].intrinsics;
      const Pose& T = truth.T_cam_target_free[fi];
      if (!circleVisible(K, T, c)) continue;
      f.circles.push_back(
          {c.id, predictCircleCentre(K, c, T, model) + noise_px * Eigen::Vector2d(N(rng), N(rng))});
    }
  }
}

void simulateFreeViews(RodSimulation& sim, const FreeViewSimOptions& o) {
  RodInput& in = sim.input;
  const CircleGridTarget target(in.target);
  Eigen::Vector3d lo = target.circles().front().centre_target, hi = lo;
  for (const auto& c : target.circles())
    lo = lo.cwiseMin(c.centre_target), hi = hi.cwiseMax(c.centre_target);
  const Eigen::Vector3d middle = 0.5 * (lo + hi);
  const double extent = (hi - lo).head<2>().maxCoeff() + target.circles().front().diameter_mm;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> U(0, 1);
  // Grid cells: corners, middle, edges.
  const int cells[9][2] = {{0, 0}, {2, 2}, {0, 2}, {2, 0}, {1, 1}, {0, 1}, {2, 1}, {1, 0}, {1, 2}};
  const int signs[4][2] = {{1, 1}, {-1, -1}, {1, -1}, {-1, 1}};
  int index = static_cast<int>(in.free_views.size());
  for (const NamedCamera& cam : in.cameras) {
    const CameraIntrinsics& K = cam.intrinsics;
    for (int j = 0; j < o.per_camera; ++j) {
      bool found = false;
      for (int attempt = 0; attempt < 400 && !found; ++attempt) {
        // Towards the middle of the image after many refusals (a tilted plate near a corner).
        const double pull = std::min(1.0, attempt / 200.0);
        const int* cell = cells[j % 9];
        const double fx = (0.2 + 0.3 * cell[0] + 0.08 * (U(rng) - 0.5)) * (1 - pull) + 0.5 * pull;
        const double fy = (0.2 + 0.3 * cell[1] + 0.08 * (U(rng) - 0.5)) * (1 - pull) + 0.5 * pull;
        const int* sg = signs[j % 4];
        const double a = sg[0] * (0.5 + 0.5 * U(rng)) * o.tilt_max_deg * kDeg;
        const double b = sg[1] * (0.5 + 0.5 * U(rng)) * o.tilt_max_deg * kDeg;
        const double roll = (2 * U(rng) - 1) * o.roll_max_deg * kDeg;
        const double fill = o.fill_min + (o.fill_max - o.fill_min) * U(rng);
        const double distance = K.fx * extent / (fill * K.width);
        const Eigen::Matrix3d R = (Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()) *
                                   Eigen::AngleAxisd(b, Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()))
                                      .toRotationMatrix();
        const Eigen::Vector2d xn = K.pixelToNormalised({fx * K.width, fy * K.height});
        Pose T = Pose::Identity();
        T.linear() = R;
        T.translation() = distance * Eigen::Vector3d(xn.x(), xn.y(), 1).normalized() - R * middle;
        found = true;
        // 12 px clear of the border: the detector measures a band and a ring around each rim.
        for (const auto& c : target.circles()) found = found && circleVisible(K, T, c, 12.0);
        if (!found) continue;
        in.free_views.push_back({cam.name, index++, {}});
        sim.truth.T_cam_target_free.push_back(T);
      }
      if (!found)
        throw InputError("rod simulation: no free view " + std::to_string(j + 1) + " of camera " +
                         cam.name + " keeps the plate in the image; lower the tilt or the fill");
    }
  }
}

}  // namespace spancal
