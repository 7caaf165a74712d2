#include "calib/line/line_simulation.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "calib/core/error.hpp"

namespace spancal {

namespace {

CameraIntrinsics paperIntrinsics(int which) {
  // Liu, Zhang, Wei 2008, Table 1 (a_x, a_y, gamma, u0, v0, k1, k2).
  CameraIntrinsics c;
  c.width = 1392;
  c.height = 1040;
  if (which == 1) {
    c.fx = 5934.2522, c.fy = 5933.545, c.skew = -0.12547, c.cx = 673.2433, c.cy = 493.9875;
    c.dist.k1 = 0.193456, c.dist.k2 = 1.476454;
  } else {
    c.fx = 5986.7660, c.fy = 5985.3804, c.skew = -0.35915, c.cx = 687.3336, c.cy = 489.8431;
    c.dist.k1 = 0.249021, c.dist.k2 = 0.156012;
  }
  return c;
}

}  // namespace

std::vector<LineSimCamera> paperRig(bool third_camera) {
  // Table 2, optimised T_c2,c1, rotation re-orthonormalised (printed to 6 digits).
  Eigen::Matrix3d R;
  R << 0.820942, -0.010886, 0.571053, -0.002254, 0.999812, 0.022134, -0.571176, -0.019427, 0.820664;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  R = svd.matrixU() * svd.matrixV().transpose();
  const Eigen::Vector3d t(449.020754, 21.550135, -167.426567);
  std::vector<LineSimCamera> rig(2);
  rig[0] = {"cam1", paperIntrinsics(1), Pose::Identity()};
  rig[1] = {"cam2", paperIntrinsics(2), Pose::Identity()};
  rig[1].T_base_cam.linear() = R;
  rig[1].T_base_cam.translation() = -t;
  if (third_camera) {
    const Eigen::Matrix3d M = Eigen::Vector3d(-1, 1, 1).asDiagonal();
    LineSimCamera c3{"cam3", paperIntrinsics(2), Pose::Identity()};
    c3.T_base_cam.linear() = M * R * M;
    c3.T_base_cam.translation() = M * (-t);
    rig.push_back(c3);
  }
  return rig;
}

Eigen::Vector2d discAreaCentroid(const CameraIntrinsics& intrinsics, const Eigen::Vector3d& centre,
                                 const Eigen::Vector3d& normal, double radius_mm) {
  const Eigen::Vector3d n = normal.normalized();
  const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  constexpr int kN = 720;
  std::vector<Eigen::Vector2d> poly(kN);
  for (int i = 0; i < kN; ++i) {
    const double th = 2 * M_PI * i / kN;
    poly[static_cast<size_t>(i)] =
        intrinsics.project(centre + radius_mm * (std::cos(th) * e1 + std::sin(th) * e2));
  }
  // Shoelace centroid, relative to the first vertex for round-off.
  const Eigen::Vector2d o = poly[0];
  double area2 = 0;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (int i = 0; i < kN; ++i) {
    const Eigen::Vector2d p = poly[static_cast<size_t>(i)] - o;
    const Eigen::Vector2d q = poly[static_cast<size_t>((i + 1) % kN)] - o;
    const double cr = p.x() * q.y() - q.x() * p.y();
    area2 += cr;
    c += (p + q) * cr;
  }
  return o + c / (3.0 * area2);
}

PlanarScene barScene(const BarTarget& target, const LineSimPlacement& placement, int clutter,
                     std::uint64_t seed, Pose* T_base_target) {
  const Eigen::Vector3d x = placement.truth.direction();
  const Eigen::Vector3d z =
      (placement.plane_normal - placement.plane_normal.dot(x) * x).normalized();
  Pose T = Pose::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = z.cross(x);
  T.linear().col(2) = z;
  T.translation() = placement.truth.first;
  if (T_base_target) *T_base_target = T;
  const auto& cfg = target.config();
  PlanarScene s;
  for (int k = 0; k < target.size(); ++k)
    s.discs.push_back({Eigen::Vector3d(target.position(k), 0, 0), target.diameter(k)});
  const double margin = 2 * cfg.spacing_mm;
  s.plate_mm = Eigen::AlignedBox2d(Eigen::Vector2d(-margin, -60),
                                   Eigen::Vector2d(target.length() + margin, 60));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(-margin + 8, target.length() + margin - 8), uy(12, 52),
      ud(0.4 * cfg.diameter_mm, 1.8 * cfg.diameter_mm);
  for (int i = 0, tries = 0; i < clutter && tries < 1000; ++tries) {
    const Disc d{Eigen::Vector3d(ux(rng), (rng() & 1) ? uy(rng) : -uy(rng), 0), ud(rng)};
    bool free = true;
    for (const auto& o : s.discs)
      free = free &&
             (o.centre_target - d.centre_target).norm() > 0.5 * (o.diameter_mm + d.diameter_mm) + 3;
    if (free) s.discs.push_back(d), ++i;
  }
  const bool white_on_black = cfg.polarity == Polarity::WhiteOnBlack;
  s.plate_level = white_on_black ? 0.08 : 0.85;
  s.disc_level = white_on_black ? 0.85 : 0.08;
  return s;
}

cv::Mat renderBarImage(const BarTarget& target, const LineSimCamera& camera,
                       const LineSimPlacement& placement, const RenderOptions& options, int clutter,
                       std::uint64_t seed) {
  Pose T_base_target;
  const PlanarScene scene = barScene(target, placement, clutter, seed, &T_base_target);
  return render(camera.intrinsics, camera.T_base_cam.inverse() * T_base_target, scene, options);
}

namespace {

struct Sampler {
  const LineSimConfig& cfg;
  const BarTarget& target;
  std::mt19937_64 rng;

  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }

  BarIdRange rangeOf(const std::string& cam) const {
    return target.rangeOf(cam).value_or(BarIdRange{0, target.size() - 1});
  }

  bool sees(const LineSimCamera& cam, const BarPlacement& bar, const BarIdRange& r) const {
    const Pose T_cam_base = cam.T_base_cam.inverse();
    for (int id = r.first; id <= r.last; ++id) {
      const Eigen::Vector3d p = T_cam_base * bar.point(target.position(id));
      if (p.z() < 100 || !cam.intrinsics.inImage(cam.intrinsics.project(p), cfg.margin_px))
        return false;
    }
    return true;
  }

  Eigen::Vector3d randomRay(const LineSimCamera& cam) {
    const auto& k = cam.intrinsics;
    const Eigen::Vector2d px(uniform(0.2, 0.8) * k.width, uniform(0.2, 0.8) * k.height);
    return cam.T_base_cam.linear() * k.pixelToNormalised(px).homogeneous();
  }

  // One placement for which camera a sees range ra and camera b sees rb, or nullopt.
  std::optional<LineSimPlacement> tryOnce(const LineSimCamera& a, const LineSimCamera& b,
                                          const BarIdRange& ra, const BarIdRange& rb) {
    const double sa = 0.5 * (target.position(ra.first) + target.position(ra.last));
    const double sb = 0.5 * (target.position(rb.first) + target.position(rb.last));
    const double D = std::abs(sb - sa);
    const Eigen::Vector3d Xa =
        a.T_base_cam.translation() + uniform(cfg.min_depth_mm, cfg.max_depth_mm) * randomRay(a);
    Eigen::Vector3d Xb = Xa;
    if (D > 0) {
      const Eigen::Vector3d Cb = b.T_base_cam.translation();
      const Eigen::Vector3d rb_dir = randomRay(b).normalized();
      const double half_p = rb_dir.dot(Xa - Cb), q = (Xa - Cb).squaredNorm() - D * D;
      const double disc = half_p * half_p - q;
      if (disc < 0) return std::nullopt;
      const double lambda = half_p + (uniform(0, 1) < 0.5 ? -1 : 1) * std::sqrt(disc);
      if (lambda < 100) return std::nullopt;
      Xb = Cb + lambda * rb_dir;
    }
    LineSimPlacement pl;
    Eigen::Vector3d d;
    if (D > 0) {
      d = (Xb - Xa) / (sb - sa);
    } else {  // same range in both: any direction roughly across the views
      d = Eigen::Vector3d(uniform(-1, 1), uniform(-0.6, 0.6), uniform(-0.5, 0.5)).normalized();
    }
    pl.truth.setDirection(d);
    pl.truth.first = Xa - sa * pl.truth.direction();
    d = pl.truth.direction();
    // Not too oblique to either camera, so the circles stay round enough to detect.
    for (const auto* c : {&a, &b})
      if (std::abs(d.dot(c->T_base_cam.linear().col(2))) > 0.7) return std::nullopt;
    if (!sees(a, pl.truth, ra) || !sees(b, pl.truth, rb)) return std::nullopt;
    // LCD plane through the bar, facing the two cameras, tilted about the bar.
    const Eigen::Vector3d mid = pl.truth.point(0.5 * target.length());
    Eigen::Vector3d v = (a.T_base_cam.translation() - mid).normalized() +
                        (b.T_base_cam.translation() - mid).normalized();
    v = (v - v.dot(d) * d).normalized();
    const double tilt = uniform(-cfg.max_plane_tilt_deg, cfg.max_plane_tilt_deg) * M_PI / 180;
    pl.plane_normal = Eigen::AngleAxisd(tilt, d) * v;
    pl.truth.setPlaneNormal(pl.plane_normal);
    for (const auto* c : {&a, &b})
      if (pl.plane_normal.dot((c->T_base_cam.translation() - mid).normalized()) < 0.3)
        return std::nullopt;
    return pl;
  }

  // LineFreePlacement: see the header.
  std::optional<LineSimPlacement> tryFree(const LineSimCamera& a, const LineSimCamera& b,
                                          const BarIdRange& ra, const BarIdRange& rb) {
    const LineFreePlacement& f = cfg.free;
    const double deg = M_PI / 180;
    const Eigen::Vector3d Ca = a.T_base_cam.translation(), Cb = b.T_base_cam.translation();
    const Eigen::Vector3d za = a.T_base_cam.linear().col(2), zb = b.T_base_cam.linear().col(2);
    const Eigen::Vector3d w = (za + zb).normalized();
    Eigen::Vector3d h = a.T_base_cam.linear().col(0) + b.T_base_cam.linear().col(0);
    h = (h - h.dot(w) * w).normalized();
    const Eigen::Vector3d v = w.cross(h);
    const Eigen::Vector3d X0 = 0.5 * (Ca + Cb) + uniform(f.min_distance_mm, f.max_distance_mm) * w;
    // Where each optical axis meets the plane through X0 facing w.
    const Eigen::Vector3d Qa = Ca + za * (w.dot(X0 - Ca) / w.dot(za));
    const Eigen::Vector3d Qb = Cb + zb * (w.dot(X0 - Cb) / w.dot(zb));
    const double sa = 0.5 * (target.position(ra.first) + target.position(ra.last));
    const double sb = 0.5 * (target.position(rb.first) + target.position(rb.last));
    // Along h, the bar runs from a's view to b's view.
    const double sign = (h.dot(Qb - Qa) >= 0) == (sb >= sa) ? 1.0 : -1.0;
    const Eigen::Vector3d d =
        Eigen::AngleAxisd(uniform(-f.max_image_turn_deg, f.max_image_turn_deg) * deg, w) *
        (Eigen::AngleAxisd(uniform(-f.max_depth_tilt_deg, f.max_depth_tilt_deg) * deg, v) *
         (sign * h));
    const Eigen::Vector3d mid = 0.5 * (Qa + Qb) + uniform(-f.max_offset_mm, f.max_offset_mm) * h +
                                uniform(-f.max_offset_mm, f.max_offset_mm) * v;
    LineSimPlacement pl;
    pl.truth.setDirection(d);
    pl.truth.first = mid - 0.5 * (sa + sb) * pl.truth.direction();
    if (!sees(a, pl.truth, ra) || !sees(b, pl.truth, rb)) return std::nullopt;
    const Eigen::Vector3d dd = pl.truth.direction();
    const Eigen::Vector3d c = pl.truth.point(0.5 * target.length());
    Eigen::Vector3d n0 = (Ca - c).normalized() + (Cb - c).normalized();
    n0 = (n0 - n0.dot(dd) * dd).normalized();
    pl.plane_normal = Eigen::AngleAxisd(uniform(-f.max_roll_deg, f.max_roll_deg) * deg, dd) * n0;
    pl.truth.setPlaneNormal(pl.plane_normal);
    return pl;
  }

  LineSimPlacement draw(const LineSimCamera& a, const LineSimCamera& b, const BarIdRange& ra,
                        const BarIdRange& rb) {
    for (int attempt = 0; attempt < 200000; ++attempt)
      if (auto p = cfg.free.enabled ? tryFree(a, b, ra, rb) : tryOnce(a, b, ra, rb)) return *p;
    throw SolveError(
        "simulate line: found no bar placement that cameras " + a.name + " and " + b.name +
        " both see (points " + std::to_string(ra.first + 1) + "-" + std::to_string(ra.last + 1) +
        " and " + std::to_string(rb.first + 1) + "-" + std::to_string(rb.last + 1) + ") between " +
        std::to_string(cfg.free.enabled ? cfg.free.min_distance_mm : cfg.min_depth_mm) + " and " +
        std::to_string(cfg.free.enabled ? cfg.free.max_distance_mm : cfg.max_depth_mm) + " mm");
  }

  TargetView observe(const LineSimCamera& cam, const LineSimPlacement& pl, const BarIdRange& r,
                     int placement) {
    std::normal_distribution<double> noise(0.0, cfg.noise_px);
    const Pose T_cam_base = cam.T_base_cam.inverse();
    const Eigen::Vector3d n_cam = T_cam_base.linear() * pl.plane_normal;
    TargetView v{placement, cam.name, -1, {}};
    for (int id = r.first; id <= r.last; ++id) {
      const Eigen::Vector3d p = T_cam_base * pl.truth.point(target.position(id));
      Eigen::Vector2d px =
          cfg.centre == SimCentreModel::ProjectedCentre
              ? cam.intrinsics.project(p)
              : discAreaCentroid(cam.intrinsics, p, n_cam, 0.5 * target.diameter(id));
      px += Eigen::Vector2d(noise(rng), noise(rng));
      v.circles.push_back({id, px});
    }
    return v;
  }
};

}  // namespace

LineSimSession simulateLineSession(const LineSimConfig& config) {
  if (config.cameras.size() < 2)
    throw InputError("simulate line: needs at least 2 cameras, got " +
                     std::to_string(config.cameras.size()));
  if (config.placements < 0 || config.evaluation_placements < 0 || !(config.noise_px >= 0))
    throw InputError("simulate line: placements and noise must not be negative");
  for (const auto& c : config.cameras) c.intrinsics.validate("simulate line, camera " + c.name);
  const BarTarget target(config.target);
  Sampler s{config, target, std::mt19937_64(config.seed)};
  LineSimSession out;
  out.input.target = config.target;
  out.truth = config.cameras;
  for (const auto& c : config.cameras) out.input.cameras.push_back({c.name, c.intrinsics});
  const auto& base = config.cameras.front();
  const int others = static_cast<int>(config.cameras.size()) - 1;
  for (int i = 0; i < config.placements; ++i) {
    const auto& other = config.cameras[static_cast<size_t>(1 + i % others)];
    LineSimPlacement pl = s.draw(base, other, s.rangeOf(base.name), s.rangeOf(other.name));
    pl.truth.placement = i;
    for (const auto& c : config.cameras)
      if (s.sees(c, pl.truth, s.rangeOf(c.name))) {
        pl.cameras.push_back(c.name);
        out.input.views.push_back(s.observe(c, pl, s.rangeOf(c.name), i));
      }
    out.placements.push_back(pl);
  }
  for (int i = 0; i < config.evaluation_placements; ++i) {
    const auto& other = config.cameras[static_cast<size_t>(1 + i % others)];
    const auto& r = config.evaluation_range;
    LineSimPlacement pl = s.draw(base, other, r, r);
    pl.truth.placement = 1000 + i;
    pl.cameras = {base.name, other.name};
    out.evaluation_views.push_back(s.observe(base, pl, r, pl.truth.placement));
    out.evaluation_views.push_back(s.observe(other, pl, r, pl.truth.placement));
    out.evaluation_placements.push_back(pl);
  }
  if (config.render) {
    auto draw = [&](const LineSimPlacement& pl) {
      for (const auto& name : pl.cameras)
        for (const auto& c : config.cameras)
          if (c.name == name) {
            RenderOptions ro = config.render_options;
            ro.seed = config.seed * 7919 + static_cast<std::uint64_t>(pl.truth.placement) * 31 +
                      static_cast<std::uint64_t>(&c - config.cameras.data());
            out.images.push_back(
                {pl.truth.placement, name,
                 renderBarImage(target, c, pl, ro, config.clutter_discs,
                                config.seed + static_cast<std::uint64_t>(pl.truth.placement))});
          }
    };
    for (const auto& pl : out.placements) draw(pl);
    for (const auto& pl : out.evaluation_placements) draw(pl);
  }
  return out;
}

}  // namespace spancal
