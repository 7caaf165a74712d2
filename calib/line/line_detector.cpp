#include "calib/line/line_detector.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include "calib/core/error.hpp"
#include "calib/line/line_map.hpp"

namespace spancal {

namespace {

struct Candidate {
  Eigen::Vector2d ideal;  // undistorted, fx * normalised (px scale)
  Eigen::Vector2d px;     // measured centre
  double area = 0;
  double along = 0;
  double sigma = 0;            // the blob measurement's predicted centre 1σ
  Eigen::Matrix2d moments_px;  // central second moments (line_gate.cpp)
};

// placement < 0: not known to the caller (the daemon detects shot by shot).
std::string who(const std::string& camera, int placement) {
  if (placement < 0) return "camera " + camera + ": ";
  return "camera " + camera + ", placement " + std::to_string(placement + 1) + ": ";
}

// RANSAC: the line through two blobs with the most inliers.
std::vector<size_t> ransacLine(const std::vector<Candidate>& c,
                               const LineDetectorOptions& options) {
  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<size_t> pick(0, c.size() - 1);
  std::vector<size_t> best;
  for (int it = 0; it < options.ransac_iterations; ++it) {
    const size_t i = pick(rng), j = pick(rng);
    if (i == j) continue;
    const Eigen::Vector2d d = (c[j].ideal - c[i].ideal).normalized();
    const Eigen::Vector2d nrm(-d.y(), d.x());
    std::vector<size_t> in;
    for (size_t k = 0; k < c.size(); ++k)
      if (std::abs(nrm.dot(c[k].ideal - c[i].ideal)) < options.line_tolerance_px) in.push_back(k);
    if (in.size() > best.size()) best = in;
  }
  return best;
}

// The inliers ordered along their total least-squares line, left to right in the image.
std::vector<Candidate> orderAlongLine(const std::vector<Candidate>& c,
                                      const std::vector<size_t>& best) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (size_t k : best) mean += c[k].ideal / static_cast<double>(best.size());
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
  for (size_t k : best) S += (c[k].ideal - mean) * (c[k].ideal - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(S);
  Eigen::Vector2d dir = es.eigenvectors().col(1);
  if (dir.x() < 0 || (dir.x() == 0 && dir.y() < 0)) dir = -dir;
  std::vector<Candidate> line;
  for (size_t k : best) {
    Candidate cand = c[k];
    cand.along = dir.dot(cand.ideal - mean);
    line.push_back(cand);
  }
  std::sort(line.begin(), line.end(),
            [](const Candidate& a, const Candidate& b) { return a.along < b.along; });
  return line;
}

// The longest run of regular gaps along the line.
std::vector<Candidate> longestRegularRun(const std::vector<Candidate>& line,
                                         const LineDetectorOptions& options) {
  size_t run_begin = 0, run_len = 1, cur_begin = 0;
  for (size_t k = 1; k < line.size(); ++k) {
    bool ok = true;
    if (k >= cur_begin + 2) {
      const double g0 = line[k - 1].along - line[k - 2].along,
                   g1 = line[k].along - line[k - 1].along;
      ok = g1 < options.max_gap_ratio * g0 && g0 < options.max_gap_ratio * g1;
    }
    if (!ok) {
      // The new gap breaks the run; the next run starts at the previous blob.
      cur_begin = k - 1;
    }
    if (k - cur_begin + 1 > run_len) run_begin = cur_begin, run_len = k - cur_begin + 1;
  }
  return {line.begin() + static_cast<long>(run_begin),
          line.begin() + static_cast<long>(run_begin + run_len)};
}

// Markers by area relative to the run's median; a circle of neither size is refused.
std::vector<bool> classifyMarkers(const std::vector<Candidate>& run, const BarTarget& target,
                                  const LineDetectorOptions& options, const std::string& w) {
  std::vector<double> areas;
  for (const auto& r : run) areas.push_back(r.area);
  std::nth_element(areas.begin(), areas.begin() + static_cast<long>(areas.size() / 2), areas.end());
  const double median = areas[areas.size() / 2];
  const auto& cfg = target.config();
  const double marker_ratio = std::pow(cfg.marker_diameter_mm / cfg.diameter_mm, 2);
  const double split = std::sqrt(marker_ratio);  // geometric midpoint of 1 and marker_ratio
  std::vector<bool> is_marker(run.size(), false);
  for (size_t k = 0; k < run.size(); ++k) {
    const double ratio = run[k].area / median;
    if (!cfg.marker_ids.empty()) is_marker[k] = marker_ratio > 1 ? ratio > split : ratio < split;
    const double expect = is_marker[k] ? marker_ratio : 1.0;
    if (ratio > options.max_area_ratio * expect || ratio * options.max_area_ratio < expect)
      throw SolveError(w + "circle " + std::to_string(k + 1) + " of the line has " +
                       std::to_string(ratio) + " times the median area: not a bar circle");
  }
  return is_marker;
}

// An indexing of the run: id of run circle k = offset + step * k.
struct Indexing {
  int offset, step, in_range;
};

// The one indexing consistent with the bar's markers that puts the most points in the
// camera's configured range (it says where the camera looks); refused when none or several.
Indexing indexRun(const std::vector<bool>& is_marker, const BarTarget& target,
                  const std::optional<BarIdRange>& range, const std::string& w) {
  const int m = static_cast<int>(is_marker.size());
  std::vector<Indexing> ok;
  for (int step : {1, -1})
    for (int offset = 0; offset < target.size(); ++offset) {
      const int last = offset + step * (m - 1);
      if (last < 0 || last >= target.size()) continue;
      bool consistent = true;
      int in_range = 0;
      for (int k = 0; k < m && consistent; ++k) {
        const int id = offset + step * k;
        consistent = is_marker[static_cast<size_t>(k)] == target.isMarker(id);
        if (!range || range->contains(id)) ++in_range;
      }
      if (consistent && in_range >= 3) ok.push_back({offset, step, in_range});
    }
  int most = 0;
  for (const auto& h : ok) most = std::max(most, h.in_range);
  ok.erase(
      std::remove_if(ok.begin(), ok.end(), [&](const Indexing& h) { return h.in_range < most; }),
      ok.end());
  auto describe = [&](const Indexing& h) {
    const int a = h.offset + 1, b = h.offset + h.step * (m - 1) + 1;
    return "points " + std::to_string(a) + ".." + std::to_string(b);
  };
  if (ok.empty()) {
    std::ostringstream pattern;
    for (int k = 0; k < m; ++k) pattern << (is_marker[static_cast<size_t>(k)] ? 'M' : 'o');
    throw SolveError(w + "no consistent indexing of the " + std::to_string(m) +
                     " collinear circles (marker pattern along the line " + pattern.str() +
                     ") with the bar's markers and the camera's range");
  }
  if (ok.size() > 1)
    throw SolveError(w + "the " + std::to_string(m) + " collinear circles fit " +
                     std::to_string(ok.size()) + " indexings (" + describe(ok[0]) + " or " +
                     describe(ok[1]) +
                     "); make a marker circle visible or configure the camera's range");
  return ok.front();
}

// The run's circles under the indexing into out.view (those in the camera's range), checked
// against the bar's projective map: a missing or extra circle shows as one far off it.
void recordIndexed(const std::vector<Candidate>& run, const Indexing& h, const BarTarget& target,
                   const CameraIntrinsics& intrinsics, const std::optional<BarIdRange>& range,
                   const LineDetectorOptions& options, const std::string& w, LineDetection& out) {
  std::vector<double> s;
  std::vector<Eigen::Vector2d> xn;
  for (size_t k = 0; k < run.size(); ++k) {
    const int id = h.offset + h.step * static_cast<int>(k);
    if (range && !range->contains(id)) continue;
    out.view.circles.push_back({id, run[k].px, run[k].sigma, run[k].area});
    out.view.circles.back().moments_px = run[k].moments_px;
    s.push_back(target.position(id));
    xn.push_back(run[k].ideal / intrinsics.fx);
  }
  std::sort(out.view.circles.begin(), out.view.circles.end(),
            [](const auto& a, const auto& b) { return a.id < b.id; });
  const LineImageMap map = fitLineMapAllPoints(s, xn);
  double ss = 0, worst = 0;
  size_t worst_k = 0;
  const auto r = lineMapResiduals(map, s, xn);
  for (size_t k = 0; k < r.size(); ++k) {
    ss += r[k] * r[k];
    if (r[k] > worst) worst = r[k], worst_k = k;
  }
  out.map_rms_px = std::sqrt(ss / static_cast<double>(r.size())) * intrinsics.fx;
  if (worst * intrinsics.fx > options.max_map_residual_px)
    throw SolveError(
        w + "inconsistent indexing: the circle taken as point " +
        std::to_string(static_cast<int>(std::lround(s[worst_k] / target.config().spacing_mm)) + 1) +
        " is " + std::to_string(worst * intrinsics.fx) +
        " px off the bar's projective map (a missing or extra circle?)");
}

}  // namespace

LineDetection detectBar(const cv::Mat& image, const BarTarget& target,
                        const CameraIntrinsics& intrinsics, const std::string& camera,
                        int placement, const LineDetectorOptions& options) {
  const std::string w = who(camera, placement);
  const std::vector<Blob> blobs = detectBlobs(image, target.config().polarity, options.blobs);
  LineDetection out;
  out.blobs = static_cast<int>(blobs.size());
  if (blobs.size() < 3)
    throw SolveError(w + std::to_string(blobs.size()) +
                     " circle(s) found; the bar needs at least 3 in view");
  std::vector<Candidate> c;
  for (const auto& b : blobs)
    c.push_back({intrinsics.pixelToNormalised(b.centre_px) * intrinsics.fx, b.centre_px, b.area_px,
                 0, b.centre_sigma_px, b.second_moments_px});
  const std::vector<size_t> best = ransacLine(c, options);
  if (best.size() < 3)
    throw SolveError(w + "no 3 collinear circles among the " + std::to_string(blobs.size()) +
                     " found");
  const std::vector<Candidate> run = longestRegularRun(orderAlongLine(c, best), options);
  out.line_blobs = static_cast<int>(run.size());
  if (run.size() < 3)
    throw SolveError(w + "no 3 evenly spaced collinear circles (longest regular run: " +
                     std::to_string(run.size()) + ")");
  const std::vector<bool> is_marker = classifyMarkers(run, target, options, w);
  const auto range = target.rangeOf(camera);
  const Indexing h = indexRun(is_marker, target, range, w);
  out.reversed = h.step < 0;
  out.view.camera = camera;
  out.view.placement = placement;
  recordIndexed(run, h, target, intrinsics, range, options, w, out);
  return out;
}

}  // namespace spancal
