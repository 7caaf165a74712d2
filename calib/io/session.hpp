#pragma once
// A calibration session on disk (docs/session-format.md): one directory with session.json
// (target, rod, cameras, placements), the intrinsics files and the images. The daemon records
// sessions in this format and `spancal solve DIR` re-solves any of them.
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "calib/core/camera.hpp"
#include "calib/core/method.hpp"
#include "calib/target/bar_target.hpp"
#include "calib/target/circle_grid_target.hpp"

namespace spancal {

inline constexpr const char* kSessionFile = "session.json";
inline constexpr int kSessionFormatVersion = 1;
// Limits on a session file's counts (docs/reliability.md): far above any real rig, low enough
// that a broken or hostile file is refused at once instead of sizing allocations and loops.
inline constexpr int kMaxSessionCameras = 64;
inline constexpr int kMaxPlacements = 500;
inline constexpr int kMaxFreeViews = 1000;  // all cameras together (a camera needs ~15-30)
inline constexpr int kMaxGridSide = 99;     // circles per row or column of the grid
inline constexpr int kMaxBarPoints = 1000;  // points on the bar

struct SessionCamera {
  SessionCamera() = default;
  SessionCamera(std::string name_, std::filesystem::path file, const CameraIntrinsics& intr,
                std::optional<IntrinsicsCovariance> cov = std::nullopt)
      : name(std::move(name_)),
        intrinsics_file(std::move(file)),
        intrinsics(intr),
        intrinsics_covariance(std::move(cov)) {}

  std::string name;
  std::filesystem::path intrinsics_file;  // relative to the session directory
  CameraIntrinsics intrinsics;
  // From the intrinsics file (intrinsics_covariance / intrinsics_sigma), if it has one.
  std::optional<IntrinsicsCovariance> intrinsics_covariance;
};

// The "tolerances" object of session.json and [tolerances] of spancald.toml
// (docs/session-format.md; read by spec::readTolerances): what is known of the accuracy of the
// inputs. Absent: every input is taken as exact (as before issue 12).
struct SessionTolerances {
  bool given = false;
  // 1σ of fx fy cx cy skew k1 k2 p1 p2 k3 for cameras whose intrinsics file has none.
  std::array<double, 10> intrinsics_sigma{};
  double rod_offset_sigma_mm = 0;  // each pin group relative to the first
  double plate_scale_sigma = 0;    // relative (pitch and diameters)
  double bar_scale_sigma = 0;      // method L: relative (the bar's spacing and diameters)
  // Temperature of rod and plate (method L: the bar) minus their reference temperature, its 1σ,
  // and the linear expansion coefficients (1/K; defaults steel, aluminium and the alkali-free
  // glass of an LCD's panel, which fixes the display's pixel pitch).
  double temperature_difference_k = 0, temperature_sigma_k = 0;
  double rod_expansion_per_k = 11.5e-6, plate_expansion_per_k = 23.1e-6;
  double bar_expansion_per_k = 3.2e-6;
};

// The field of a method's tolerance key ("rod_offset_sigma_mm", …; MethodTraits::tolerance_keys);
// throws std::logic_error for a key SessionTolerances has not.
double toleranceValue(const SessionTolerances& t, std::string_view key);

// Method R's rod: pin groups at offsets along the translation direction (target frame).
struct RodGroupSpec {
  std::string name;
  double offset_mm = 0;
  std::vector<std::string> cameras;  // cameras that see the target when it sits on this group
};
struct RodSpec {
  Eigen::Vector3d direction_target = Eigen::Vector3d::UnitX();
  std::vector<RodGroupSpec> groups;
};

struct SessionView {
  std::string camera;
  std::string group;            // method R: the pin group the target sat on; empty for L
  std::filesystem::path image;  // relative to the session directory
};

// A view of the target held freely in front of one camera (issue 24; no rod, no pin, no partner
// camera): it informs that camera's intrinsics. Its index is its position in Session::free_views.
struct SessionFreeView {
  std::string camera;
  std::filesystem::path image;  // relative to the session directory
};

struct SessionPlacement {
  int index = 0;
  std::vector<SessionView> views;
};

struct Session {
  std::filesystem::path dir;
  std::string id;
  std::string created;  // ISO 8601 UTC
  Method method = Method::R;
  std::string base_camera;
  std::vector<SessionCamera> cameras;
  CircleGridTargetConfig grid;               // method R target
  RodSpec rod;                               // method R
  BarTargetConfig bar;                       // method L target
  std::vector<SessionPlacement> placements;  // none: a session of free views only (intrinsics)
  std::vector<SessionFreeView> free_views;   // in the order of FreeView::index
  SessionTolerances tolerances;

  // Index into `cameras`, or -1.
  int cameraIndex(const std::string& name) const;
  const SessionCamera& camera(const std::string& name) const;  // throws InputError
};

// Reads and checks session.json and every intrinsics file it names. Throws InputError naming the
// file and key (or camera) at fault. Images are not read here. A session may hold free views
// only (no placements, one camera or more): `spancal intrinsics --session` calibrates it, a
// solve refuses it (requirePlacements).
Session loadSession(const std::filesystem::path& dir);
// Throws InputError when the session has no placements (free views only: nothing to solve
// extrinsically), saying what calibrates such a session.
void requirePlacements(const Session& session);
// Writes session.json (atomically) and the intrinsics files into session.dir.
void saveSession(const Session& session);
nlohmann::json sessionToJson(const Session& session);
// The "tolerances" object as session.json carries it (the keys of method `m`).
nlohmann::json tolerancesToJson(const SessionTolerances& tolerances, Method m);

// Reads one view's image (8- or 16-bit, one channel) and checks it against the camera's
// intrinsics; throws InputError naming the file and the camera.
cv::Mat loadViewImage(const Session& session, const std::string& camera,
                      const std::filesystem::path& image);
inline cv::Mat loadViewImage(const Session& session, const SessionView& view) {
  return loadViewImage(session, view.camera, view.image);
}

class JsonNode;
// The "target" object of a method-R session (docs/session-format.md) or of a target file given
// alone; throws InputError. The session's readers are calib/io/spec_reader.hpp.
CircleGridTargetConfig parseCircleGridTarget(const JsonNode& target);
// Method L's bar as session.json writes it (point numbers 1-based, as in the paper).
nlohmann::json barTargetToJson(const BarTargetConfig& bar);

}  // namespace spancal
