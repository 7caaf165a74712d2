#include "calib/guidance/image_figures.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "calib/core/error.hpp"

namespace spancal::guidance {

namespace {

double fullScale(const cv::Mat& image) { return image.depth() == CV_16U ? 65535.0 : 255.0; }

void requireGrey(const cv::Mat& image, const char* who) {
  if (image.empty() || image.channels() != 1 || (image.depth() != CV_8U && image.depth() != CV_16U))
    throw InputError(std::string(who) + ": needs an 8- or 16-bit one-channel image");
}

// Percentile of an 8/16-bit image from its histogram.
double percentile(const cv::Mat& image, double q) {
  const int bins = image.depth() == CV_16U ? 65536 : 256;
  std::vector<std::size_t> h(static_cast<std::size_t>(bins), 0);
  for (int y = 0; y < image.rows; ++y) {
    if (image.depth() == CV_16U) {
      const auto* p = image.ptr<std::uint16_t>(y);
      for (int x = 0; x < image.cols; ++x) ++h[p[x]];
    } else {
      const auto* p = image.ptr<std::uint8_t>(y);
      for (int x = 0; x < image.cols; ++x) ++h[p[x]];
    }
  }
  const double target = q * double(image.total());
  double acc = 0;
  for (int i = 0; i < bins; ++i) {
    acc += double(h[static_cast<std::size_t>(i)]);
    if (acc >= target) return i;
  }
  return bins - 1;
}

// The central-difference gradient of an ideal sampled step is C/2 per px: that reads as a
// σ of 2/√(2π) ≈ 0.80 px even for a perfectly sharp edge; removed in quadrature.
constexpr double kDifferenceFloorPx = 0.7979;

}  // namespace

SharpnessFigure measureSharpness(const cv::Mat& image, const SharpnessOptions& o) {
  requireGrey(image, "sharpness");
  SharpnessFigure out;
  // Working images kept per thread: six full-size float images allocated afresh on every call
  // cost more in page faults than the filtering itself (the service measures every frame).
  thread_local cv::Mat f, gx, gy, mag, lo, hi;
  image.convertTo(f, CV_32F);
  cv::Sobel(f, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
  cv::Sobel(f, gy, CV_32F, 0, 1, 3, 1.0 / 8.0);
  cv::magnitude(gx, gy, mag);
  // Local dark and bright level within ±6 px: the step's full contrast for σ up to ~2 px.
  const cv::Mat k = cv::getStructuringElement(cv::MORPH_RECT, {13, 13});
  cv::erode(f, lo, k);
  cv::dilate(f, hi, k);
  const double min_contrast = o.min_contrast_fraction * fullScale(image);

  struct Edge {
    float g, c;
  };
  std::vector<Edge> edges;
  for (int y = 1; y + 1 < f.rows; ++y) {
    const float* m0 = mag.ptr<float>(y - 1);
    const float* m1 = mag.ptr<float>(y);
    const float* m2 = mag.ptr<float>(y + 1);
    const float* ax = gx.ptr<float>(y);
    const float* ay = gy.ptr<float>(y);
    const float* l = lo.ptr<float>(y);
    const float* h = hi.ptr<float>(y);
    for (int x = 1; x + 1 < f.cols; ++x) {
      const float g = m1[x];
      const float c = h[x] - l[x];
      if (c < min_contrast || g < 0.1f * c) continue;
      // Non-maximum suppression along the gradient, quantised to 0/45/90/135 degrees.
      const float dx = std::abs(ax[x]), dy = std::abs(ay[x]);
      float a = 0, b = 0;
      if (dy <= 0.4142f * dx) {
        a = m1[x - 1], b = m1[x + 1];
      } else if (dx <= 0.4142f * dy) {
        a = m0[x], b = m2[x];
      } else if ((ax[x] > 0) == (ay[x] > 0)) {
        a = m0[x - 1], b = m2[x + 1];
      } else {
        a = m0[x + 1], b = m2[x - 1];
      }
      if (g >= a && g > b) edges.push_back({g, c});
    }
  }
  if (static_cast<int>(edges.size()) < o.min_edge_pixels) {
    out.reason = "too few edges with contrast above " + std::to_string(int(min_contrast)) +
                 " grey levels (" + std::to_string(edges.size()) + " edge pixels)";
    out.edge_pixels = static_cast<int>(edges.size());
    return out;
  }
  // The strongest edges relative to their own contrast: the sharpest parts of the image.
  std::sort(edges.begin(), edges.end(),
            [](const Edge& a, const Edge& b) { return a.g / a.c > b.g / b.c; });
  const std::size_t n =
      std::max<std::size_t>(static_cast<std::size_t>(o.min_edge_pixels),
                            static_cast<std::size_t>(o.edge_fraction * double(edges.size())));
  std::vector<double> sig;
  double gsum = 0, csum = 0;
  for (std::size_t i = 0; i < n && i < edges.size(); ++i) {
    sig.push_back(edges[i].c / (std::sqrt(2 * std::numbers::pi) * edges[i].g));
    gsum += edges[i].g;
    csum += edges[i].c;
  }
  std::nth_element(sig.begin(), sig.begin() + long(sig.size() / 2), sig.end());
  const double raw = sig[sig.size() / 2];
  out.edge_sigma_px = std::sqrt(std::max(raw * raw - kDifferenceFloorPx * kDifferenceFloorPx, 0.0));
  out.peak_gradient = gsum / double(sig.size());
  out.contrast = csum / double(sig.size());
  out.edge_pixels = static_cast<int>(sig.size());
  out.measurable = true;
  return out;
}

ExposureFigure measureExposure(const cv::Mat& image) {
  requireGrey(image, "exposure");
  ExposureFigure e;
  const double full = fullScale(image);
  e.mean_grey = cv::mean(image)[0];
  e.mean_fraction = e.mean_grey / full;
  cv::Mat sat, dark;
  cv::compare(image, full, sat, cv::CMP_GE);
  cv::compare(image, 0.02 * full, dark, cv::CMP_LE);
  e.saturated_fraction = double(cv::countNonZero(sat)) / double(image.total());
  e.dark_fraction = double(cv::countNonZero(dark)) / double(image.total());
  e.bright_level = percentile(image, 0.995);
  char buf[160];
  if (e.saturated_fraction > 0.002) {
    std::snprintf(buf, sizeof buf,
                  "saturated (%.1f %% of pixels at full scale): shorten the exposure",
                  100 * e.saturated_fraction);
    e.hint = buf;
  } else if (e.bright_level < 0.35 * full) {
    std::snprintf(buf, sizeof buf,
                  "underexposed (bright level %.0f %% of full scale): lengthen the exposure",
                  100 * e.bright_level / full);
    e.hint = buf;
  } else {
    e.hint = "ok";
  }
  return e;
}

}  // namespace spancal::guidance
