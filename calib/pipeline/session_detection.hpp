#pragma once
// A session's views detected once (issue 20): every method's detector behind one interface, one
// record of a view's detection, one function that detects a whole session. The solve, the rig
// check, the result record and the service all read the same record; the service hands the
// detections it made shot by shot to the solve instead of detecting every image again.
//
//   target --CalibrationMethod::detector()--> ViewDetector (the target's geometry built once)
//   image --ViewDetector::detect()--> ViewDetection (a refusal is a value, with the reason)
//   session + detector --detectSession()--> SessionDetections (one DetectedView per view, in
//   session order: the placements' views, then the free views)
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "calib/core/camera.hpp"
#include "calib/core/pose.hpp"
#include "calib/io/session.hpp"
#include "calib/optim/observation.hpp"

namespace spancal {

// One camera's image of the target, as any method detects it.
struct ViewDetection {
  bool found = false;
  std::string reason;          // why not (empty when found)
  CircleObservations circles;  // the target's points seen (ids 0-based), with their 1σ
  // Method R: the plate's pose from the homography of the detected centres (an initial value,
  // good to a degree: enough for the guidance's "too oblique"); none for the bar.
  std::optional<Pose> T_cam_target;
};

// Detects one method's target in camera images. Built once per target by
// CalibrationMethod::detector(); detect() is const and may be called from several threads.
class ViewDetector {
 public:
  virtual ~ViewDetector() = default;
  // `camera` is the camera's name (method L's bar reads its point range by it); `intrinsics`
  // sizes the image and gives the plate's pose. An image of another size is refused (a value).
  virtual ViewDetection detect(const std::string& camera, const CameraIntrinsics& intrinsics,
                               const cv::Mat& image) const = 0;
};

// Why `image` cannot be of a camera with these intrinsics (another size, both named); none when
// it can. Every ViewDetector refuses such an image with this reason.
std::optional<std::string> imageSizeMismatch(const CameraIntrinsics& intrinsics,
                                             const cv::Mat& image);

// One view of a session and what the detector found in it: a placement's view, or a free view
// (issue 24: the target held freely in front of one camera; placement -1, no group).
struct DetectedView {
  int placement = 0;  // SessionPlacement::index (0-based); -1 for a free view
  std::string camera;
  std::string group;  // method R: the pin group; empty for L and for a free view
  std::string image;  // as the session lists it (relative to the session folder)
  ViewDetection detection;
  int free_view = -1;  // a free view: its index in Session::free_views (FreeView::index)

  bool isFreeView() const { return free_view >= 0; }
  // "placement 3" or "free view 2" (1-based, as every message numbers them).
  std::string where() const;
};

// Every view of a session, in session order (placements and their views, then the free views).
using SessionDetections = std::vector<DetectedView>;

// The camera models views are detected with, by camera name.
using CameraModels = std::map<std::string, CameraIntrinsics>;
// The session's own intrinsics (what a solve detects with; a check uses the committed models).
CameraModels sessionCameraModels(const Session& session);

// Reads every view's image (loadViewImage: InputError naming the file and camera) and detects
// the target in it with `models` (a camera without a model: InputError), on up to `threads`
// threads (calib/core/parallel.hpp; 0: every core). The result does not depend on the thread
// count: each view fills its own slot.
SessionDetections detectSession(const Session& session, const ViewDetector& detector,
                                const CameraModels& models, int threads = 0);

// Detections made elsewhere (the service, shot by shot) must be the session's views, one each, in
// its order; throws InputError naming the first view that differs.
void requireDetectionsOf(const Session& session, const SessionDetections& detections);

// The placements' found views as a problem's views (calib/optim/observation.hpp): method R's pin
// group resolved by name (an unknown one: InputError), -1 without one (method L).
std::vector<TargetView> targetViewsOf(const Session& session, const SessionDetections& detections);
// The found free views as a problem's (RodInput::free_views), in session order; a refused one is
// left out as a refused placement view is (its reason stays in the detections).
std::vector<FreeView> freeViewsOf(const SessionDetections& detections);

// Throws SolveError naming the first camera with no found placement view, listing each of its
// views and why it was refused (`what` names the target: "the target", "the bar"). Free views do
// not count: they tell a camera's intrinsics, not where it is.
void requireEveryCameraDetected(const Session& session, const SessionDetections& detections,
                                const std::string& what);

// The detector's predicted 1σ of a view's centres: the median (the result record's figure) and
// the RMS (the rig check's noise scale); 0 without circles.
double medianCentreSigmaPx(const CircleObservations& circles);
double rmsCentreSigmaPx(const CircleObservations& circles);

}  // namespace spancal
