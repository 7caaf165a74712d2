#include "calib/pipeline/session_detection.hpp"

#include <algorithm>
#include <cmath>

#include "calib/core/error.hpp"
#include "calib/core/parallel.hpp"

namespace spancal {

std::optional<std::string> imageSizeMismatch(const CameraIntrinsics& in, const cv::Mat& image) {
  if (image.cols == in.width && image.rows == in.height) return std::nullopt;
  return "image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
         ", the intrinsics are for " + std::to_string(in.width) + "x" + std::to_string(in.height);
}

CameraModels sessionCameraModels(const Session& s) {
  CameraModels m;
  for (const auto& c : s.cameras) m[c.name] = c.intrinsics;
  return m;
}

std::string DetectedView::where() const {
  return isFreeView() ? "free view " + std::to_string(free_view + 1)
                      : "placement " + std::to_string(placement + 1);
}

namespace {

// The session's views in session order, as detections still to be made.
SessionDetections viewsOf(const Session& s) {
  SessionDetections out;
  for (const auto& placement : s.placements)
    for (const auto& view : placement.views)
      out.push_back({placement.index, view.camera, view.group, view.image.string(), {}, -1});
  for (std::size_t i = 0; i < s.free_views.size(); ++i)
    out.push_back(
        {-1, s.free_views[i].camera, "", s.free_views[i].image.string(), {}, static_cast<int>(i)});
  return out;
}

}  // namespace

SessionDetections detectSession(const Session& s, const ViewDetector& detector,
                                const CameraModels& models, int threads) {
  SessionDetections out = viewsOf(s);
  // A 16-camera session is 160 PNG decodes and detections, ~20 % of the whole solve's CPU: each
  // view on its own, into its slot.
  parallelFor(out.size(), threads, [&](std::size_t i) {
    const auto model = models.find(out[i].camera);
    if (model == models.end())
      throw InputError(s.dir.string() + ": no camera model for camera '" + out[i].camera + "' (" +
                       out[i].where() + ", " + out[i].image + ")");
    out[i].detection = detector.detect(out[i].camera, model->second,
                                       loadViewImage(s, out[i].camera, out[i].image));
  });
  return out;
}

void requireDetectionsOf(const Session& s, const SessionDetections& detections) {
  std::size_t i = 0;
  for (const DetectedView& view : viewsOf(s)) {
    const std::string where =
        s.dir.string() + ": " + view.where() + " camera '" + view.camera + "' (" + view.image + ")";
    if (i >= detections.size()) throw InputError(where + ": no detection was handed over");
    const DetectedView& d = detections[i++];
    if (d.placement != view.placement || d.free_view != view.free_view || d.camera != view.camera ||
        d.group != view.group || d.image != view.image)
      throw InputError(where + ": the detection handed over is of " + d.where() + " camera '" +
                       d.camera + "' (" + d.image + ")");
  }
  if (i != detections.size())
    throw InputError(s.dir.string() + ": " + std::to_string(detections.size() - i) +
                     " detection(s) handed over for views the session does not list");
}

std::vector<TargetView> targetViewsOf(const Session& s, const SessionDetections& detections) {
  std::vector<TargetView> views;
  for (const auto& d : detections) {
    if (!d.detection.found || d.isFreeView()) continue;
    int group = -1;
    if (!d.group.empty()) {
      for (std::size_t g = 0; g < s.rod.groups.size(); ++g)
        if (s.rod.groups[g].name == d.group) group = static_cast<int>(g);
      if (group < 0)
        throw InputError(s.dir.string() + ": placement " + std::to_string(d.placement + 1) +
                         " camera '" + d.camera + "': unknown rod group '" + d.group + "'");
    }
    views.push_back({d.placement, d.camera, group, d.detection.circles});
  }
  return views;
}

std::vector<FreeView> freeViewsOf(const SessionDetections& detections) {
  std::vector<FreeView> views;
  for (const auto& d : detections)
    if (d.isFreeView() && d.detection.found)
      views.push_back({d.camera, d.free_view, d.detection.circles});
  return views;
}

void requireEveryCameraDetected(const Session& s, const SessionDetections& detections,
                                const std::string& what) {
  for (const auto& cam : s.cameras) {
    const bool any = std::any_of(detections.begin(), detections.end(), [&](const auto& d) {
      return d.camera == cam.name && d.detection.found && !d.isFreeView();
    });
    if (any) continue;
    std::string why;
    for (const auto& d : detections)
      if (d.camera == cam.name && !d.isFreeView())
        why += "\n  placement " + std::to_string(d.placement + 1) + " (" + d.image +
               "): " + d.detection.reason;
    throw SolveError("camera '" + cam.name + "': " + what + " was not found in any of its views" +
                     (why.empty() ? std::string(" (it has no views)") : why));
  }
}

double medianCentreSigmaPx(const CircleObservations& circles) {
  if (circles.empty()) return 0;
  std::vector<double> sig;
  sig.reserve(circles.size());
  for (const auto& c : circles) sig.push_back(c.sigma_px);
  std::nth_element(sig.begin(), sig.begin() + static_cast<long>(sig.size() / 2), sig.end());
  return sig[sig.size() / 2];
}

double rmsCentreSigmaPx(const CircleObservations& circles) {
  if (circles.empty()) return 0;
  double s2 = 0;
  for (const auto& c : circles) s2 += c.sigma_px * c.sigma_px;
  return std::sqrt(s2 / static_cast<double>(circles.size()));
}

}  // namespace spancal
