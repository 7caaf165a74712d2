// Frozen copy of calib/detect/blob_detector.cpp at commit 64ced65 (before issue 23), moved to
// namespace spancal::baseline: the A/B reference that bench_detect and bench_detect_accuracy time
// and score against the product detector in the same run. Not product code; do not edit.
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "bench/detect/baseline/blob_measure.hpp"
#include "bench/detect/baseline/segmentation.hpp"
#include "calib/core/error.hpp"
#include "calib/detect/blob.hpp"

namespace spancal::baseline {

namespace detail {

namespace {
constexpr int kTile = 16;  // half-resolution pixels per threshold tile

// Tile minima / maxima, then over a neighbourhood reaching half the largest blob; threshold
// midway (s.tile_threshold), binary image of the pixels beyond it. Integer grey levels, so
// "v > t" is "v > floor(t)" and "v < t" is "v < ceil(t)": one integer compare per pixel.
template <typename T>
cv::Mat thresholdTiles(const cv::Mat& half, Polarity polarity, double min_range,
                       const BlobOptions& o, Segmentation& s) {
  const int tx = (half.cols + kTile - 1) / kTile, ty = (half.rows + kTile - 1) / kTile;
  cv::Mat tmin(ty, tx, CV_32F), tmax(ty, tx, CV_32F);
  // Per column over the rows of one band of tiles (element-wise: the compiler vectorises
  // it), then per tile over its columns.
  const int cols = half.cols, rows = half.rows;  // locals: the uint8 stores cannot alias them
  std::vector<T> col_lo(static_cast<size_t>(cols)), col_hi(col_lo.size());
  for (int j = 0; j < ty; ++j) {
    std::fill(col_lo.begin(), col_lo.end(), std::numeric_limits<T>::max());
    std::fill(col_hi.begin(), col_hi.end(), std::numeric_limits<T>::lowest());
    T* lo = col_lo.data();
    T* hi = col_hi.data();
    for (int y = j * kTile; y < std::min(rows, (j + 1) * kTile); ++y) {
      const T* hv = half.ptr<T>(y);
      for (int x = 0; x < cols; ++x) {
        lo[x] = hv[x] < lo[x] ? hv[x] : lo[x];
        hi[x] = hv[x] > hi[x] ? hv[x] : hi[x];
      }
    }
    for (int i = 0; i < tx; ++i) {
      const int x0 = i * kTile, x1 = std::min(cols, (i + 1) * kTile);
      tmin.at<float>(j, i) = *std::min_element(lo + x0, lo + x1);
      tmax.at<float>(j, i) = *std::max_element(hi + x0, hi + x1);
    }
  }
  const int reach = static_cast<int>(std::ceil(o.max_diameter_px / 4.0 / kTile)) + 1;
  const cv::Mat kern = cv::getStructuringElement(cv::MORPH_RECT, {2 * reach + 1, 2 * reach + 1});
  cv::erode(tmin, tmin, kern, {-1, -1}, 1, cv::BORDER_REPLICATE);
  cv::dilate(tmax, tmax, kern, {-1, -1}, 1, cv::BORDER_REPLICATE);
  s.tile_threshold.create(ty, tx, CV_32F);
  const bool bright = polarity == Polarity::WhiteOnBlack;
  const float none =
      bright ? std::numeric_limits<float>::max() : std::numeric_limits<float>::lowest();
  cv::Mat ithr(ty, tx, CV_32S);  // bright: v > ithr; dark: v < ithr
  for (int j = 0; j < ty; ++j)
    for (int i = 0; i < tx; ++i) {
      const float a = tmin.at<float>(j, i), b = tmax.at<float>(j, i);
      const bool flat = !(b - a >= min_range);
      const float t = flat ? none : 0.5f * (a + b);
      s.tile_threshold.at<float>(j, i) = t;
      ithr.at<int>(j, i) =
          flat ? (bright ? std::numeric_limits<int>::max() : std::numeric_limits<int>::lowest())
               : static_cast<int>(bright ? std::floor(t) : std::ceil(t));
    }
  // The tile thresholds spread over the columns (clamped to T: "never" stays never), so the
  // compare is element-wise and vectorises.
  cv::Mat bin(half.size(), CV_8U);
  std::vector<T> thr(static_cast<size_t>(cols));
  for (int y = 0; y < rows; ++y) {
    if (y % kTile == 0) {
      const int* tv = ithr.ptr<int>(y / kTile);
      for (int x = 0; x < cols; ++x)
        thr[static_cast<size_t>(x)] = static_cast<T>(std::clamp<int>(
            tv[x / kTile], std::numeric_limits<T>::lowest(), std::numeric_limits<T>::max()));
    }
    const T* hv = half.ptr<T>(y);
    const T* t = thr.data();
    uint8_t* bv = bin.ptr<uint8_t>(y);
    if (bright)
      for (int x = 0; x < cols; ++x) bv[x] = hv[x] > t[x] ? 255 : 0;
    else
      for (int x = 0; x < cols; ++x) bv[x] = hv[x] < t[x] ? 255 : 0;
  }
  return bin;
}
}  // namespace

Segmentation segment(const cv::Mat& image, Polarity polarity, const BlobOptions& o) {
  if (image.empty() || image.channels() != 1 || (image.depth() != CV_8U && image.depth() != CV_16U))
    throw InputError("blob detection: the image must be 8- or 16-bit single-channel (got type " +
                     std::to_string(image.type()) + ", " + std::to_string(image.cols) + "x" +
                     std::to_string(image.rows) + ")");
  Segmentation s;
  s.full_scale = image.depth() == CV_8U ? 255.0 : 65535.0;
  const cv::Mat even = image(cv::Rect(0, 0, image.cols & ~1, image.rows & ~1));
  cv::Mat half;  // INTER_AREA on the native type (its 2×2 mean, rounded), no float image
  cv::resize(even, half, cv::Size(even.cols / 2, even.rows / 2), 0, 0, cv::INTER_AREA);
  cv::Mat bin;
  if (half.depth() == CV_8U)
    bin = thresholdTiles<uint8_t>(half, polarity, o.min_contrast * s.full_scale, o, s);
  else
    bin = thresholdTiles<uint16_t>(half, polarity, o.min_contrast * s.full_scale, o, s);
  // Labels alone (connectedComponentsWithStats costs ~10× more per frame), then the same
  // statistics in one pass: bounding box, area, centroid = Σx / area (OpenCV's layout; the
  // background, label 0, is left empty: no seed comes from it).
  s.components = cv::connectedComponents(bin, s.labels, 8, CV_32S);
  const int n = s.components;
  std::vector<int> x0(static_cast<size_t>(n), std::numeric_limits<int>::max()),
      y0 = x0, x1(static_cast<size_t>(n), -1), y1 = x1, area(static_cast<size_t>(n), 0);
  std::vector<int64_t> sx(static_cast<size_t>(n), 0), sy = sx;
  for (int y = 0; y < s.labels.rows; ++y) {
    const int* lv = s.labels.ptr<int>(y);
    for (int x = 0; x < s.labels.cols; ++x) {
      const auto l = static_cast<size_t>(lv[x]);
      if (l == 0) continue;
      x0[l] = std::min(x0[l], x);
      x1[l] = std::max(x1[l], x);
      y0[l] = std::min(y0[l], y);
      y1[l] = y;
      ++area[l];
      sx[l] += x;
      sy[l] += y;
    }
  }
  s.stats.create(n, cv::CC_STAT_MAX, CV_32S);
  s.centroids.create(n, 2, CV_64F);
  for (int l = 0; l < n; ++l) {
    int* st = s.stats.ptr<int>(l);
    double* ce = s.centroids.ptr<double>(l);
    const auto k = static_cast<size_t>(l);
    const bool any = area[k] > 0;
    st[cv::CC_STAT_LEFT] = any ? x0[k] : 0;
    st[cv::CC_STAT_TOP] = any ? y0[k] : 0;
    st[cv::CC_STAT_WIDTH] = any ? x1[k] - x0[k] + 1 : 0;
    st[cv::CC_STAT_HEIGHT] = any ? y1[k] - y0[k] + 1 : 0;
    st[cv::CC_STAT_AREA] = area[k];
    ce[0] = any ? static_cast<double>(sx[k]) / area[k] : 0;
    ce[1] = any ? static_cast<double>(sy[k]) / area[k] : 0;
  }
  return s;
}

double Segmentation::thresholdAtHalf(double x, double y) const {
  const int i = std::clamp(static_cast<int>(x) / kTile, 0, tile_threshold.cols - 1);
  const int j = std::clamp(static_cast<int>(y) / kTile, 0, tile_threshold.rows - 1);
  return tile_threshold.at<float>(j, i);
}

std::vector<BlobSeed> seeds(const Segmentation& s, const BlobOptions& o) {
  std::vector<BlobSeed> out;
  for (int l = 1; l < s.components; ++l) {
    const int* st = s.stats.ptr<int>(l);
    const double area_full = 4.0 * st[cv::CC_STAT_AREA];
    if (area_full < o.min_area_px || area_full > o.max_area_px) continue;
    BlobSeed seed;
    seed.bbox_half = cv::Rect(st[cv::CC_STAT_LEFT], st[cv::CC_STAT_TOP], st[cv::CC_STAT_WIDTH],
                              st[cv::CC_STAT_HEIGHT]);
    seed.label = l;
    seed.threshold = s.thresholdAtHalf(s.centroids.at<double>(l, 0), s.centroids.at<double>(l, 1));
    out.push_back(seed);
  }
  return out;
}

}  // namespace detail

std::vector<Blob> detectBlobs(const cv::Mat& image, Polarity polarity, const BlobOptions& o) {
  const detail::Segmentation seg = detail::segment(image, polarity, o);
  std::vector<Blob> blobs;
  for (const auto& seed : detail::seeds(seg, o)) {
    Blob b;
    if (detail::measureBlob(image, seg.labels, seed, polarity, o, seg.full_scale, b))
      blobs.push_back(b);
  }
  std::sort(blobs.begin(), blobs.end(),
            [](const Blob& a, const Blob& b) { return a.area_px > b.area_px; });
  return blobs;
}

}  // namespace spancal::baseline
