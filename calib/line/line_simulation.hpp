#pragma once
// Simulation of method L's set-up (Liu, Zhang, Wei 2008, section 3): cameras with known
// intrinsics, a bar of collinear circles placed freely in front of pairs of them, the
// detections each camera makes, and the truth. A pure function of its configuration (and
// seed). `paperRig()` is their experiment: 2 Daheng 1392x1040 cameras, Table 1 intrinsics
// (f ~ 5934 px, skew, k1, k2), ~850 mm working distance. Their printed T_c2,c1 (Table 2,
// optimised) cannot be rendered as printed (the views diverge); with camera 2 at -t the optical
// axes cross ~810 mm out as their experiment describes (docs: shared/METHODS.md), so
// T_base_cam2 = [R_Table2 | -t_Table2].
//
// Each placement is drawn for one pair (the base camera and one other, in turn): the centre of
// each camera's configured range of points is put on a random ray of that camera, at a random
// depth for the first, at the depth that gives the bar's true length for the second, and the
// placement is kept when every point of both ranges is in the image. The circles lie on a
// plane containing the bar (the LCD), turned towards the cameras with a random tilt; it
// matters for the area centroids (the default observations) and for rendering.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "calib/core/pose.hpp"
#include "calib/line/line_types.hpp"
#include "calib/render/render.hpp"

namespace spancal {

struct LineSimCamera {
  std::string name;
  CameraIntrinsics intrinsics;
  Pose T_base_cam = Pose::Identity();
};

// The paper's 2 cameras; with `third_camera`, a mirror image of camera 2 on the other side of
// camera 1 (x -> -x) that uses the same points 12-21, for 3-camera tests.
std::vector<LineSimCamera> paperRig(bool third_camera = false);

enum class SimCentreModel {
  ProjectedCentre,  // the image of the circle's centre (no perspective bias)
  AreaCentroid,     // the area centroid of the imaged disc (what a blob detector measures)
};

// Placements as an operator makes them by hand in front of a pair of cameras (instead of the
// range centres on random rays): the bar's middle (between the two cameras' ranges) near where
// the pair's optical axes meet the plane at `distance` along their bisector w, the bar along
// the pair's horizontal turned about w ("in the image") and out of the plane facing w ("in
// depth"), and the display turned about the bar from facing the pair. All uniform.
struct LineFreePlacement {
  bool enabled = false;
  double min_distance_mm = 1050, max_distance_mm = 1150;  // along w from the mid-baseline
  double max_offset_mm = 30;                              // of the bar's middle, across w
  double max_image_turn_deg = 8;                          // bar about w
  double max_depth_tilt_deg = 10;                         // bar out of the plane facing w
  double max_roll_deg = 40;  // display about the bar from facing the pair
};

struct LineSimConfig {
  BarTargetConfig target = paperBarConfig();
  std::vector<LineSimCamera> cameras = paperRig();
  int placements = 40;
  int evaluation_placements = 3;       // new placements for the paper's check
  BarIdRange evaluation_range{7, 13};  // points 8-14, seen by both cameras of the pair
  double noise_px = 0.03;              // Gaussian, per coordinate
  // What the detector measures, and what the solver's default model predicts.
  SimCentreModel centre = SimCentreModel::AreaCentroid;
  double min_depth_mm = 850, max_depth_mm = 1250;  // of the first camera's range centre
  double margin_px = 30;                           // points stay this far inside the image
  double max_plane_tilt_deg = 30;  // LCD plane tilt about the bar from facing the cameras
  LineFreePlacement free;          // when enabled, replaces the ray sampling above
  std::uint64_t seed = 1;
  // Images: when true, every view (calibration and evaluation) is also rendered exactly
  // (calib/render) with `clutter_discs` stray circles of random size on the LCD off the bar.
  bool render = false;
  RenderOptions render_options{8, 0.7, 1.0, 8, 1, 0, 0};
  int clutter_discs = 8;
};

struct LineSimPlacement {
  BarPlacement truth;                                       // base frame
  Eigen::Vector3d plane_normal = Eigen::Vector3d::UnitZ();  // LCD plane, base frame
  std::vector<std::string> cameras;                         // cameras with a view of it
};

struct LineSimImage {
  int placement = 0;
  std::string camera;
  cv::Mat image;
};

struct LineSimSession {
  LineSolveInput input;                      // what the solver gets
  std::vector<LineSimCamera> truth;          // cameras with their true T_base_cam
  std::vector<LineSimPlacement> placements;  // truth of the calibration placements
  // The paper's check: new placements whose evaluation points both cameras of a pair see.
  std::vector<TargetView> evaluation_views;
  std::vector<LineSimPlacement> evaluation_placements;
  std::vector<LineSimImage> images;  // with config.render
};

// Throws InputError when the configuration is unusable and SolveError when no placement
// satisfying the visibility constraints is found.
LineSimSession simulateLineSession(const LineSimConfig& config);

// The LCD of one placement as a renderer scene: the bar's circles along the target X axis
// (point id k at X = k * spacing), `clutter` stray discs off the bar, frame X = bar direction,
// Z = plane normal; T_base_target returned.
PlanarScene barScene(const BarTarget& target, const LineSimPlacement& placement, int clutter,
                     std::uint64_t seed, Pose* T_base_target);
// One rendered view of a placement.
cv::Mat renderBarImage(const BarTarget& target, const LineSimCamera& camera,
                       const LineSimPlacement& placement, const RenderOptions& options, int clutter,
                       std::uint64_t seed);

// Area centroid (px) of the image of a disc (centre, unit normal, radius, camera frame),
// through the full camera model, from a 720-gon of the projected boundary.
Eigen::Vector2d discAreaCentroid(const CameraIntrinsics& intrinsics, const Eigen::Vector3d& centre,
                                 const Eigen::Vector3d& normal, double radius_mm);

}  // namespace spancal
