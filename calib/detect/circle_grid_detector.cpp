#include "calib/detect/circle_grid_detector.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "calib/core/error.hpp"
#include "calib/detect/segmentation.hpp"
#include "calib/geometry/homography.hpp"

namespace spancal {

namespace {

using Clock = std::chrono::steady_clock;
double msBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct Candidate {
  Eigen::Vector2d p;  // undistorted pixels when intrinsics are given, else pixels
  double area = 0;
  int blob = 0;  // index into the blob list
};

Eigen::Vector2d apply(const Eigen::Matrix3d& H, const Eigen::Vector2d& X) {
  const Eigen::Vector3d h = H * X.homogeneous();
  return h.head<2>() / h.z();
}

// |det ∂(image)/∂(plane)| at X: image area per mm² of target.
double areaScale(const Eigen::Matrix3d& H, const Eigen::Vector2d& X) {
  const Eigen::Vector3d h = H * X.homogeneous();
  const double u = h.x() / h.z(), v = h.y() / h.z();
  Eigen::Matrix2d J;
  J << H(0, 0) - u * H(2, 0), H(0, 1) - u * H(2, 1), H(1, 0) - v * H(2, 0), H(1, 1) - v * H(2, 1);
  return std::abs(J.determinant()) / (h.z() * h.z());
}

// Affine map plane → image through three correspondences (as a 3×3 with last row 0 0 1).
bool affineFrom3(const Eigen::Vector2d X[3], const Eigen::Vector2d x[3], Eigen::Matrix3d& A) {
  Eigen::Matrix3d P;
  for (int k = 0; k < 3; ++k) P.col(k) = X[k].homogeneous();
  if (std::abs(P.determinant()) < 1e-9 * P.norm() * P.norm()) return false;
  Eigen::Matrix<double, 2, 3> Q;
  for (int k = 0; k < 3; ++k) Q.col(k) = x[k];
  A.setIdentity();
  A.topRows<2>() = Q * P.inverse();
  return std::abs(A.topLeftCorner<2, 2>().determinant()) > 1e-12;
}

struct Hypothesis {
  int origin = -1, x_marker = -1, corner = -1;  // candidate indices
  std::vector<int> cand_of_id;                  // -1 = not found
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  int count = 0;
};

class Grower {
 public:
  Grower(const CircleGridTarget& t, const std::vector<Candidate>& c,
         const CircleGridDetectorOptions& o)
      : target_(t), cands_(c), opt_(o) {}

  // Match predicted circles to candidates with the current H; returns the number matched.
  // Only ids flagged in `allowed` are predicted (growth from the seeds outwards keeps every
  // prediction a short extrapolation of the current fit).
  int match(Hypothesis& h, const std::vector<char>& allowed, double gate_pitch,
            double area_tol) const {
    const int n = target_.size();
    const double pitch = std::min(target_.config().pitch_x_mm, target_.config().pitch_y_mm);
    std::vector<int> ids(static_cast<size_t>(n), -1);
    std::vector<double> dist(static_cast<size_t>(n), 1e300);
    for (int id = 0; id < n; ++id) {
      if (!allowed[static_cast<size_t>(id)]) continue;
      const auto& tc = target_.circle(id);
      const Eigen::Vector2d X = tc.centre_target.head<2>();
      const Eigen::Vector2d pred = apply(h.H, X);
      const double s = areaScale(h.H, X);
      const double gate = gate_pitch * pitch * std::sqrt(s);
      const double expect = s * M_PI * tc.diameter_mm * tc.diameter_mm / 4;
      for (size_t k = 0; k < cands_.size(); ++k) {
        const double d = (cands_[k].p - pred).norm();
        const double ratio = cands_[k].area / expect;
        if (d < gate && d < dist[static_cast<size_t>(id)] && ratio < area_tol &&
            ratio > 1 / area_tol) {
          dist[static_cast<size_t>(id)] = d;
          ids[static_cast<size_t>(id)] = static_cast<int>(k);
        }
      }
    }
    // A candidate claimed by two predictions goes to the nearer one.
    for (int a = 0; a < n; ++a)
      for (int b = a + 1; b < n; ++b)
        if (ids[static_cast<size_t>(a)] >= 0 &&
            ids[static_cast<size_t>(a)] == ids[static_cast<size_t>(b)]) {
          const int loser = dist[static_cast<size_t>(a)] <= dist[static_cast<size_t>(b)] ? b : a;
          ids[static_cast<size_t>(loser)] = -1;
        }
    h.cand_of_id = ids;
    h.count = static_cast<int>(std::count_if(ids.begin(), ids.end(), [](int v) { return v >= 0; }));
    return h.count;
  }

  // Homography through the matched circles (false when they do not determine one).
  bool refit(Hypothesis& h) const {
    std::vector<Eigen::Vector2d> X, x;
    for (int id = 0; id < target_.size(); ++id)
      if (h.cand_of_id[static_cast<size_t>(id)] >= 0) {
        X.push_back(target_.circle(id).centre_target.head<2>());
        x.push_back(cands_[static_cast<size_t>(h.cand_of_id[static_cast<size_t>(id)])].p);
      }
    if (X.size() < 4) return false;
    try {
      h.H = homographyDlt(X, x);
    } catch (const SolveError&) {
      return false;
    }
    return true;
  }

  void grow(Hypothesis& h) const {
    const int n = target_.size(), N = target_.config().cols;
    std::vector<int> prev(static_cast<size_t>(n), -1);
    prev[static_cast<size_t>(target_.smallId())] = h.origin;
    prev[static_cast<size_t>(target_.largeOnXAxisId())] = h.x_marker;
    prev[static_cast<size_t>(target_.largeCornerId())] = h.corner;
    bool all = false;
    for (int it = 0; it < 16; ++it) {
      // Allowed: the grid neighbours (8-neighbourhood) of what is matched so far; when that
      // stops growing, once every id (circles beyond an occluded gap).
      std::vector<char> allowed(static_cast<size_t>(n), all ? 1 : 0);
      for (int id = 0; id < n && !all; ++id) {
        if (prev[static_cast<size_t>(id)] < 0) continue;
        const auto& c = target_.circle(id);
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di) {
            const int i = c.i + di, j = c.j + dj;
            if (i >= 1 && j >= 1 && i <= N && j <= target_.config().rows)
              allowed[static_cast<size_t>(target_.idOf(i, j))] = 1;
          }
      }
      // The start is affine (three markers): one area scale for the whole plate, where a
      // steeply tilted plate's near circles are twice the area of its far ones. The first match
      // takes the area tolerance squared; every later one, on a homography, the plain one.
      const double area_tol =
          it == 0 ? opt_.area_tolerance * opt_.area_tolerance : opt_.area_tolerance;
      match(h, allowed, opt_.match_gate_pitch, area_tol);
      if (h.count >= 4 && !refit(h)) break;
      if (h.cand_of_id == prev) {
        if (all) break;
        all = true;
      }
      prev = h.cand_of_id;
    }
    // The seeds must have been confirmed as what the hypothesis says they are.
    if (h.cand_of_id[static_cast<size_t>(target_.smallId())] != h.origin ||
        h.cand_of_id[static_cast<size_t>(target_.largeOnXAxisId())] != h.x_marker ||
        h.cand_of_id[static_cast<size_t>(target_.largeCornerId())] != h.corner)
      h.count = 0;
  }

 private:
  const CircleGridTarget& target_;
  const std::vector<Candidate>& cands_;
  const CircleGridDetectorOptions& opt_;
};

CircleGridDetection refuse(CircleGridDetection d, GridRefusal why, const std::string& text) {
  d.refusal = why;
  d.reason = text;
  d.circles.clear();
  return d;
}

// Circle-like blobs only: a partly hidden or merged blob fails the rim checks. Positions in
// undistorted pixels when the camera is known.
std::vector<Candidate> circleLike(const std::vector<Blob>& blobs,
                                  const CircleGridDetectorOptions& opt) {
  std::vector<Candidate> cands;
  for (size_t i = 0; i < blobs.size(); ++i) {
    const Blob& b = blobs[i];
    if (!(b.ellipse_residual_px <= opt.max_ellipse_residual_px) ||
        b.edge_coverage < opt.min_edge_coverage || b.fill < 0.75 || b.fill > 1.1)
      continue;
    Eigen::Vector2d p = b.centre_px;
    if (opt.camera) {
      const Eigen::Vector2d xn = opt.camera->pixelToNormalised(p);
      p = Eigen::Vector2d(opt.camera->fx * xn.x() + opt.camera->skew * xn.y() + opt.camera->cx,
                          opt.camera->fy * xn.y() + opt.camera->cy);
    }
    cands.push_back({p, b.area_px, static_cast<int>(i)});
  }
  return cands;
}

// Candidates for the small centre circle and the large markers: area against the median area
// of the 6 nearest candidates.
struct SizeClasses {
  std::vector<int> small, large;
};

SizeClasses sizeClasses(const std::vector<Candidate>& cands) {
  SizeClasses out;
  for (size_t i = 0; i < cands.size(); ++i) {
    std::vector<std::pair<double, double>> nb;  // (distance, area)
    for (size_t j = 0; j < cands.size(); ++j)
      if (j != i) nb.emplace_back((cands[j].p - cands[i].p).squaredNorm(), cands[j].area);
    const size_t k = std::min<size_t>(6, nb.size());
    std::partial_sort(nb.begin(), nb.begin() + static_cast<long>(k), nb.end());
    std::vector<double> a;
    for (size_t j = 0; j < k; ++j) a.push_back(nb[j].second);
    std::nth_element(a.begin(), a.begin() + static_cast<long>(a.size() / 2), a.end());
    const double ratio = cands[i].area / a[a.size() / 2];
    if (ratio < 0.5) out.small.push_back(static_cast<int>(i));
    if (ratio > 2.0) out.large.push_back(static_cast<int>(i));
  }
  return out;
}

// Every assignment of the three marker circles grown into a grid, most circles first; at equal
// counts the paper's rule decides (the marker nearer the origin in the image is the one on the
// X axis).
std::vector<Hypothesis> grownHypotheses(const CircleGridTarget& target,
                                        const std::vector<Candidate>& cands,
                                        const SizeClasses& sizes, const Grower& grower) {
  const Eigen::Vector2d Xo = target.circle(target.smallId()).centre_target.head<2>();
  const Eigen::Vector2d Xa = target.circle(target.largeOnXAxisId()).centre_target.head<2>();
  const Eigen::Vector2d Xb = target.circle(target.largeCornerId()).centre_target.head<2>();
  std::vector<Hypothesis> hyps;
  for (int o : sizes.small)
    for (int a : sizes.large)
      for (int b : sizes.large) {
        if (a == b) continue;
        Hypothesis h;
        h.origin = o;
        h.x_marker = a;
        h.corner = b;
        const Eigen::Vector2d X[3] = {Xo, Xa, Xb};
        const Eigen::Vector2d x[3] = {cands[static_cast<size_t>(o)].p,
                                      cands[static_cast<size_t>(a)].p,
                                      cands[static_cast<size_t>(b)].p};
        if (!affineFrom3(X, x, h.H)) continue;
        // The printed face is seen from its front (the target's -Z side): its X, Y axes keep
        // their turning sense in the image. A mirrored assignment is the back of the plate —
        // never seen — yet under strong perspective it can explain more circles than the
        // true one grown from an affine start (a plate tilted 45°, issue 24's free views).
        if (!(h.H.topLeftCorner<2, 2>().determinant() > 0)) continue;
        grower.grow(h);
        if (h.count > 0) hyps.push_back(h);
      }
  auto obeysRule = [&](const Hypothesis& h) {
    const auto& po = cands[static_cast<size_t>(h.origin)].p;
    return (cands[static_cast<size_t>(h.x_marker)].p - po).norm() <
           (cands[static_cast<size_t>(h.corner)].p - po).norm();
  };
  std::sort(hyps.begin(), hyps.end(), [&](const Hypothesis& p, const Hypothesis& q) {
    return p.count != q.count ? p.count > q.count : obeysRule(p) && !obeysRule(q);
  });
  return hyps;
}

// A runner-up explaining nearly as many circles with another assignment (0 when none).
const Hypothesis* rivalOf(const std::vector<Hypothesis>& hyps,
                          const CircleGridDetectorOptions& opt) {
  const Hypothesis& best = hyps.front();
  for (size_t k = 1; k < hyps.size(); ++k) {
    const Hypothesis& r = hyps[k];
    if (r.count < opt.ambiguity_ratio * best.count) break;
    bool differs = false;
    for (size_t id = 0; id < best.cand_of_id.size(); ++id)
      differs |= r.cand_of_id[id] >= 0 && r.cand_of_id[id] != best.cand_of_id[id];
    if (differs) return &r;
  }
  return nullptr;
}

// The final check against the fitted grid: a circle far off it (a centroid pulled by something
// touching it) is dropped, then the grid refitted without it.
Hypothesis dropOffGrid(Hypothesis fin, const CircleGridTarget& target,
                       const std::vector<Candidate>& cands, const Grower& grower,
                       const CircleGridDetectorOptions& opt) {
  const double resid_floor = opt.camera ? 1.5 : 3.0;  // perspective bias (+ distortion)
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<double> r;
    for (int id = 0; id < target.size(); ++id)
      if (const int c = fin.cand_of_id[static_cast<size_t>(id)]; c >= 0)
        r.push_back((apply(fin.H, target.circle(id).centre_target.head<2>()) -
                     cands[static_cast<size_t>(c)].p)
                        .norm());
    std::vector<double> sorted = r;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2),
                     sorted.end());
    const double lim = std::max(resid_floor, 5 * sorted[sorted.size() / 2]);
    size_t k = 0;
    for (int id = 0; id < target.size(); ++id)
      if (fin.cand_of_id[static_cast<size_t>(id)] >= 0 && r[k++] > lim)
        fin.cand_of_id[static_cast<size_t>(id)] = -1;
    if (!grower.refit(fin)) break;
  }
  return fin;
}

// The identified circles with their blobs and grid residuals.
void recordCircles(const Hypothesis& fin, const CircleGridTarget& target,
                   const std::vector<Candidate>& cands, const std::vector<Blob>& blobs,
                   CircleGridDetection& out) {
  for (int id = 0; id < target.size(); ++id) {
    const int c = fin.cand_of_id[static_cast<size_t>(id)];
    if (c < 0) continue;
    const Candidate& cd = cands[static_cast<size_t>(c)];
    const Blob& b = blobs[static_cast<size_t>(cd.blob)];
    DetectedCircle dc;
    dc.id = id;
    dc.centre_px = b.centre_px;
    dc.area_px = b.area_px;
    dc.centre_sigma_px = b.centre_sigma_px;
    dc.grid_residual_px = (apply(fin.H, target.circle(id).centre_target.head<2>()) - cd.p).norm();
    dc.blob = b;
    out.circles.push_back(dc);
  }
  out.H_image_target = fin.H;
}

}  // namespace

CircleGridDetection detectCircleGrid(const cv::Mat& image, const CircleGridTarget& target,
                                     const CircleGridDetectorOptions& opt) {
  CircleGridDetection out;
  const auto t0 = Clock::now();
  const Polarity pol = target.config().polarity;
  const detail::Segmentation seg = detail::segment(image, pol, opt.blob);
  const auto t1 = Clock::now();
  std::vector<Blob> blobs;
  detail::MeasureScratch scratch;
  for (const auto& seed : detail::seeds(seg, opt.blob)) {
    Blob b;
    if (detail::measureBlob(image, seg.labels, seed, pol, opt.blob, seg.full_scale, scratch, b))
      blobs.push_back(b);
  }
  const auto t2 = Clock::now();
  out.blobs_found = static_cast<int>(blobs.size());
  auto finish = [&](CircleGridDetection d) {
    const auto t3 = Clock::now();
    d.timings.segment_ms = msBetween(t0, t1);
    d.timings.measure_ms = msBetween(t1, t2);
    d.timings.identify_ms = msBetween(t2, t3);
    d.timings.total_ms = msBetween(t0, t3);
    return d;
  };

  const std::vector<Candidate> cands = circleLike(blobs, opt);
  if (cands.size() < 3)
    return finish(
        refuse(out, GridRefusal::TargetAbsent,
               "target absent: " + std::to_string(cands.size()) + " circle-like blobs found (" +
                   std::to_string(blobs.size()) +
                   " blobs in all); check exposure, focus and that the target is in view"));
  const SizeClasses sizes = sizeClasses(cands);
  const Grower grower(target, cands, opt);
  const std::vector<Hypothesis> hyps = grownHypotheses(target, cands, sizes, grower);
  if (hyps.empty()) {
    std::ostringstream s;
    if (cands.size() >= static_cast<size_t>(opt.min_circles)) {
      s << "orientation cannot be established: " << cands.size() << " circles found but the "
        << "marker pattern is not (" << sizes.small.size() << " small-circle and "
        << sizes.large.size() << " large-circle candidates; need the small centre circle and "
        << "both large markers visible and unoccluded)";
      return finish(refuse(out, GridRefusal::OrientationAmbiguous, s.str()));
    }
    s << "target absent: " << cands.size() << " circle-like blobs, no " << target.config().cols
      << "x" << target.config().rows << " grid with its markers among them";
    return finish(refuse(out, GridRefusal::TargetAbsent, s.str()));
  }
  const Hypothesis& best = hyps.front();
  if (best.count < opt.min_circles)
    return finish(refuse(out, GridRefusal::TooFewCircles,
                         "too few circles: " + std::to_string(best.count) + " of " +
                             std::to_string(target.size()) + " identified, at least " +
                             std::to_string(opt.min_circles) + " needed"));
  if (const Hypothesis* rival = rivalOf(hyps, opt))
    return finish(refuse(out, GridRefusal::OrientationAmbiguous,
                         "orientation ambiguous: two assignments of the marker circles explain " +
                             std::to_string(best.count) + " and " + std::to_string(rival->count) +
                             " circles; check that the target matches the configuration"));
  recordCircles(dropOffGrid(best, target, cands, grower, opt), target, cands, blobs, out);
  if (static_cast<int>(out.circles.size()) < opt.min_circles)
    return finish(refuse(out, GridRefusal::TooFewCircles,
                         "too few circles: " + std::to_string(out.circles.size()) +
                             " consistent with the grid, at least " +
                             std::to_string(opt.min_circles) + " needed"));
  return finish(out);
}

}  // namespace spancal
