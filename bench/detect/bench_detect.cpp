// Detection on rendered 1282×1026 frames of method R's rig (issue 2), on one core:
//  - ours: detectCircleGrid (EdgeEllipse and GreyMoments centres), then cv::solvePnP;
//  - baseline: the same with the detector as it was before issue 23 (bench/detect/baseline),
//    so old and new are timed in one run (--benchmark_enable_random_interleaving=true);
//  - peer: cv::findCirclesGrid (SimpleBlobDetector) + cv::solvePnP on the same frames.
// Counters: per-stage time of ours (ms, wall), circles found, the centre error RMS / max against
// the exact area centroid of each imaged disc (the quantity both detectors measure), and for
// ours the largest centre difference to the baseline (same ids).
#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include <cmath>
#include <vector>

#include "bench/detect/baseline/baseline.hpp"
#include "calib/detect/circle_grid_detector.hpp"
#include "calib/render/disc_image.hpp"
#include "calib/render/render.hpp"
#include "tests/calib/render/rig.hpp"

namespace spancal {
namespace {

struct Frame {
  Pose T;
  cv::Mat image;
  std::vector<Eigen::Vector2d> truth;  // exact area centroid per id
};

const CircleGridTarget& target() {
  static const CircleGridTarget t{CircleGridTargetConfig{}};
  return t;
}

const std::vector<Frame>& frames() {
  static const std::vector<Frame> f = [] {
    cv::setNumThreads(1);
    std::vector<Frame> out;
    const CameraIntrinsics cam = testrig::referenceCamera();
    int seed = 1;
    for (const auto& [z, tilt, axis, roll] :
         {std::tuple{800.0, 0.2, 0.0, 0.1}, std::tuple{760.0, 0.5, 0.7, -0.4},
          std::tuple{840.0, 0.7, 2.0, 0.3}}) {
      Frame fr;
      fr.T = testrig::targetPose(z, tilt, axis, roll);
      RenderOptions o;
      o.noise_sigma = 1.0;
      o.blur_sigma_px = 1.0;
      o.gain_x = 0.2;
      o.seed = static_cast<uint64_t>(seed++);
      fr.image = render(cam, fr.T, sceneFromCircleGrid(target()), o);
      for (const auto& c : target().circles())
        fr.truth.push_back(imageOfDisc(cam, fr.T, {c.centre_target, c.diameter_mm}).centroid_px);
      out.push_back(fr);
    }
    return out;
  }();
  return f;
}

cv::Mat cameraMatrix() {
  const CameraIntrinsics c = testrig::referenceCamera();
  return (cv::Mat_<double>(3, 3) << c.fx, c.skew, c.cx, 0, c.fy, c.cy, 0, 0, 1);
}
cv::Mat distCoeffs() {
  const auto d = testrig::referenceCamera().dist.asArray();
  return (cv::Mat_<double>(1, 5) << d[0], d[1], d[2], d[3], d[4]);
}

struct ErrorStats {
  double s2 = 0, max = 0;
  int n = 0;
  void add(double e) {
    s2 += e * e;
    max = std::max(max, e);
    ++n;
  }
};

void setErrorCounters(benchmark::State& st, const ErrorStats& e, int frames_run) {
  st.counters["circles_per_frame"] = static_cast<double>(e.n) / frames_run;
  st.counters["centre_rms_px"] = std::sqrt(e.s2 / std::max(1, e.n));
  st.counters["centre_max_px"] = e.max;
}

using Detector = CircleGridDetection (*)(const cv::Mat&, const CircleGridTarget&,
                                         const CircleGridDetectorOptions&);

void BM_Ours(benchmark::State& st, CentreMethod method, Detector detect) {
  const auto& fs = frames();
  CircleGridDetectorOptions opt;
  opt.blob.method = method;
  const cv::Mat K = cameraMatrix(), D = distCoeffs();
  double seg = 0, meas = 0, ident = 0;
  size_t k = 0;
  for (auto _ : st) {
    const Frame& f = fs[k++ % fs.size()];
    const CircleGridDetection d = detect(f.image, target(), opt);
    std::vector<cv::Point3f> obj;
    std::vector<cv::Point2f> img;
    for (const auto& c : d.circles) {
      const auto& p = target().circle(c.id).centre_target;
      obj.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.f);
      img.emplace_back(static_cast<float>(c.centre_px.x()), static_cast<float>(c.centre_px.y()));
    }
    cv::Mat rvec, tvec;
    if (obj.size() >= 4) cv::solvePnP(obj, img, K, D, rvec, tvec);
    benchmark::DoNotOptimize(tvec.data);
    seg += d.timings.segment_ms;
    meas += d.timings.measure_ms;
    ident += d.timings.identify_ms;
  }
  const double n = static_cast<double>(st.iterations());
  st.counters["segment_ms"] = seg / n;
  st.counters["measure_ms"] = meas / n;
  st.counters["identify_ms"] = ident / n;
  ErrorStats e;  // accuracy, outside the timed loop
  double to_baseline = 0;
  int unmatched = 0;  // circles found by one detector and not the other
  for (const Frame& f : fs) {
    const CircleGridDetection d = detect(f.image, target(), opt);
    const CircleGridDetection b = baseline::detectCircleGrid(f.image, target(), opt);
    std::vector<const DetectedCircle*> by_id(f.truth.size(), nullptr);
    for (const auto& c : b.circles) by_id[static_cast<size_t>(c.id)] = &c;
    int common = 0;
    for (const auto& c : d.circles) {
      e.add((c.centre_px - f.truth[static_cast<size_t>(c.id)]).norm());
      if (const DetectedCircle* o = by_id[static_cast<size_t>(c.id)]) {
        to_baseline = std::max(to_baseline, (c.centre_px - o->centre_px).norm());
        ++common;
      }
    }
    unmatched += static_cast<int>(d.circles.size() + b.circles.size()) - 2 * common;
  }
  setErrorCounters(st, e, static_cast<int>(fs.size()));
  st.counters["to_baseline_max_px"] = to_baseline;
  st.counters["unmatched"] = unmatched;
}

cv::Ptr<cv::SimpleBlobDetector> peerBlobDetector() {
  cv::SimpleBlobDetector::Params p;
  p.filterByColor = true;
  p.blobColor = 255;  // white on black
  p.filterByArea = true;
  p.minArea = 50;
  p.maxArea = 60000;  // the Ø60 markers are ~10 000 px² here
  p.filterByCircularity = false;
  p.filterByInertia = false;
  p.filterByConvexity = false;
  return cv::SimpleBlobDetector::create(p);
}

void BM_PeerFindCirclesGrid(benchmark::State& st) {
  const auto& fs = frames();
  const auto blob = peerBlobDetector();
  const cv::Mat K = cameraMatrix(), D = distCoeffs();
  size_t k = 0;
  int failures = 0;
  for (auto _ : st) {
    const Frame& f = fs[k++ % fs.size()];
    std::vector<cv::Point2f> centres;
    const bool ok =
        cv::findCirclesGrid(f.image, cv::Size(7, 7), centres, cv::CALIB_CB_SYMMETRIC_GRID, blob);
    if (!ok) {
      ++failures;
      continue;
    }
    // The peer cannot tell the grid's orientation; its points are matched to ids by nearest
    // ground truth (only for the pose call here, which the peer could not do on its own).
    std::vector<cv::Point3f> obj;
    for (const auto& p : centres) {
      size_t best = 0;
      double bd = 1e300;
      for (size_t i = 0; i < f.truth.size(); ++i) {
        const double d = (f.truth[i] - Eigen::Vector2d(p.x, p.y)).norm();
        if (d < bd) bd = d, best = i;
      }
      const auto& X = target().circle(static_cast<int>(best)).centre_target;
      obj.emplace_back(static_cast<float>(X.x()), static_cast<float>(X.y()), 0.f);
    }
    cv::Mat rvec, tvec;
    cv::solvePnP(obj, centres, K, D, rvec, tvec);
    benchmark::DoNotOptimize(tvec.data);
  }
  st.counters["failures"] = failures;
  ErrorStats e;
  for (const Frame& f : fs) {
    std::vector<cv::Point2f> centres;
    if (!cv::findCirclesGrid(f.image, cv::Size(7, 7), centres, cv::CALIB_CB_SYMMETRIC_GRID, blob))
      continue;
    for (const auto& p : centres) {
      double bd = 1e300;
      for (const auto& t : f.truth) bd = std::min(bd, (t - Eigen::Vector2d(p.x, p.y)).norm());
      e.add(bd);
    }
  }
  setErrorCounters(st, e, static_cast<int>(fs.size()));
}

BENCHMARK_CAPTURE(BM_Ours, EdgeEllipse, CentreMethod::EdgeEllipse, &detectCircleGrid)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Ours, GreyMoments, CentreMethod::GreyMoments, &detectCircleGrid)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Ours, BaselineEdgeEllipse, CentreMethod::EdgeEllipse,
                  &baseline::detectCircleGrid)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Ours, BaselineGreyMoments, CentreMethod::GreyMoments,
                  &baseline::detectCircleGrid)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PeerFindCirclesGrid)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace spancal

BENCHMARK_MAIN();
