#pragma once
// The result record of one solve (docs/output-format.md "The result record"): written once by
// the solve into the session folder, it describes the calibration whole — for every camera the
// camera model the extrinsics belong to (the intrinsics as refined, or as given, flagged), its
// T_base_cam, covariances, residual scale and dof; the inputs as the solve took them; per view
// the points and the solver's residuals at them (with the refined intrinsics and target scale);
// every check with its verdict; the software version. The report (calib/report) is built from
// it and nothing else of the solve, so `spancal report` on a solved session does not solve.
//
// Joint covariance (version 2): besides each camera's 6×6 and 10×10 blocks the record holds the
// joint covariance of everything estimated (calib/optim/joint_covariance.hpp), from which
// relativePoseSigma() gives the 1σ of the transform between any two cameras.
#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "calib/core/camera.hpp"
#include "calib/core/extrinsics.hpp"
#include "calib/core/method.hpp"
#include "calib/core/pose.hpp"
#include "calib/optim/joint_covariance.hpp"

namespace spancal {

struct Session;

inline constexpr const char* kResultRecordFile = "solution.json";
inline constexpr const char* kResultRecordFormat = "spancal-result";
// 2: the joint covariance (a version-1 record has none: solve the session again).
inline constexpr int kResultRecordVersion = 2;
// Bounds of what a record may hold (a broken or hostile file is refused before it sizes loops):
// the session's own limits (calib/io/session.hpp) and a grid's or bar's worth of points.
inline constexpr int kMaxRecordViews = 64 * 500;
inline constexpr int kMaxRecordViewPoints = 99 * 99;
// Rows of the joint covariance: a pose and a camera model per camera, and the rod's offsets.
inline constexpr int kMaxJointParameters = 16 * 64 + 64 + 1;

// One observed point of a view and the solver's residual there (predicted − observed, px).
struct RecordPoint {
  int id = 0;
  Eigen::Vector2d observed_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d residual_px = Eigen::Vector2d::Zero();
};

// One image of the session: what the detector said and, when it entered the fit, its points.
struct RecordView {
  int placement = 0;  // 0-based, as in the session
  std::string camera;
  std::string image;  // relative to the session folder
  bool found = false;
  std::string reason;  // why refused (empty when found)
  int circles = 0;
  double centre_sigma_px = 0;  // median predicted 1σ of the centres (method R; 0: not given)
  bool fitted = false;         // its points entered the adjustment
  std::vector<RecordPoint> points;
  std::optional<Pose> T_cam_target;  // method R: the plate in the camera, from the solution
  double loo_rms_px = -1;            // its prediction RMS with its placement left out (-1: none)
};

// A camera's input as the solve took it.
struct RecordInputCamera {
  std::string name;
  std::string intrinsics_file;  // relative to the session folder
  CameraIntrinsics intrinsics;  // as given
  // The prior the solve used: "file" (the intrinsics file's covariance), "tolerances"
  // (intrinsics_sigma), "none" (taken as exact).
  std::string covariance_source = "none";
  IntrinsicsCovariance covariance = IntrinsicsCovariance::Zero();
  // Free views of this camera handed to the solve (target found; issue 24): how many views its
  // intrinsics were estimated from besides the placements.
  int free_views = 0;
};

// A free view of the session (issue 24) and what the detector found in it.
struct RecordFreeView {
  int index = 0;  // 0-based, in session.json's free_views
  std::string camera;
  std::string image;  // relative to the session folder
  bool found = false;
  std::string reason;  // why refused (empty when found)
  int circles = 0;
};

// The inputs other than the intrinsics as the solve left them (refined − given, in prior σ).
struct RecordRefinedInputs {
  double target_scale = 1;  // R: the plate's pitch and diameters; L: the bar's spacing
  double target_scale_shift_sigma = 0;
  std::vector<double> group_offsets_mm, group_offset_shift_sigma;  // method R, per pin group
  double residual_sigma_px = 0;  // σ the image residuals were weighted with (0: unweighted)
  int passes = 0;
};

// One stage of the solve, in the order solved (R: closed form, joint adjustment; L: linear
// solution, bundle adjustment); the last is `solution`. Per camera its fit and how far the final
// T_base_cam is from the stage's: what the offline summary prints, whatever the method.
struct RecordStage {
  std::string name;
  struct Camera {
    std::string camera;
    double rms_px = 0;
    double rotation_change_arcsec = 0, translation_change_mm = 0;  // to the final T_base_cam
  };
  std::vector<Camera> cameras;
};

struct RecordModelFit {
  bool checked = false;
  bool pass = true;
  std::string message;
  double sigma0_px = 0, predicted_sigma_px = 0;  // 0 where the method's gate gives none
  struct Camera {
    std::string camera;
    double sigma0_px = 0, chi2_ratio = 0, size_error = 0;
  };
  std::vector<Camera> cameras;
};

struct RecordLeaveOneOut {
  bool run = false;
  double prediction_rms_px = 0, fitted_rms_px = 0;
  double max_shift_arcsec = 0, max_shift_mm = 0;
  int skipped = 0;
  struct Placement {
    int placement = 0;
    bool checked = false;
    std::string skipped;  // why not
    double rms_px = 0, shift_arcsec = 0, shift_mm = 0;
  };
  std::vector<Placement> placements;
};

// The method's own check (R: the paper's reverse calculation; L: the distance check) as a table.
struct RecordCheckTable {
  std::string title, explanation;
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  std::string headline;
  std::string unavailable;  // non-empty: the check could not run, and why
};

// A placement of the target in the base frame: a plate's outline or the bar's two ends.
struct RecordOutline {
  int placement = 0;
  std::vector<Eigen::Vector3d> points_base;
  bool closed = true;
};

// A quality gate as the writer evaluated it (the service: spancald's [gates]; `spancal solve`:
// its --max-rms-px).
struct RecordGate {
  std::string gate, subject;
  double value = 0, limit = 0;
  bool upper = true;
  bool pass = true;
  std::string unit;
};

struct ResultRecord {
  int version = kResultRecordVersion;
  std::string written_by;  // "spancal <version>"
  std::string created;     // ISO 8601 UTC
  std::string session_id;
  std::string session_fingerprint;  // sessionFingerprint() of the session solved
  Method method = Method::R;
  bool leave_one_out_requested = true;  // as asked (leave_one_out says whether it ran)
  bool projected_centre_model = false;  // method R's measurement model
  std::vector<RecordInputCamera> inputs;
  // session.json's target, rod or bar and tolerances objects (temperature included), as given.
  nlohmann::json session_inputs = nlohmann::json::object();
  // Every camera: T_base_cam, covariances, the intrinsics the extrinsics were solved with
  // (intrinsics_refined says which), residual scale and dof, error budget; per view RMS.
  ExtrinsicsSolution solution;
  // Of everything estimated, with the cross blocks (empty: method L's pair-wise scheme).
  JointCovariance joint_covariance;
  RecordRefinedInputs refined;
  std::vector<RecordStage> stages;
  std::vector<RecordView> views;
  std::vector<RecordFreeView> free_views;  // in session order
  RecordModelFit model_fit;
  RecordLeaveOneOut leave_one_out;
  RecordCheckTable method_check;
  std::vector<RecordOutline> targets;
  std::vector<RecordGate> gates;
  std::string gates_source;
  std::vector<std::string> notes;

  const CameraExtrinsics* camera(const std::string& name) const;
};

// The transform between two cameras of a record and its 1σ from the joint covariance
// (joint_covariance.hpp): what a measurement system using cameras a and b together needs; the
// per-camera blocks alone miss the correlation the shared placements give them. Throws
// InputError naming the camera (not in the record, or no block: re-solve).
RelativePoseSigma relativePoseSigma(const ResultRecord& record, const std::string& camera_a,
                                    const std::string& camera_b);

// "fnv1a64:<16 hex>" of session.json's bytes and of every view's placement, camera and image:
// which session (and which images) a record was solved from. Throws InputError when
// session.json cannot be read.
std::string sessionFingerprint(const Session& session);
// Why `record` is not the result of `session` (its fingerprint, cameras or given intrinsics
// differ); empty when it is.
std::string recordMismatch(const ResultRecord& record, const Session& session);

// Throws InputError naming the key when a number is not finite.
nlohmann::json resultRecordToJson(const ResultRecord& record);
// Throws InputError naming `file` and the key at fault (missing, wrong type, out of range,
// another format or version).
ResultRecord resultRecordFromJson(const nlohmann::json& j, const std::string& file);
// Writes dir/solution.json atomically; returns its path.
std::filesystem::path writeResultRecord(const std::filesystem::path& dir,
                                        const ResultRecord& record, unsigned mode = 0644);
ResultRecord readResultRecord(const std::filesystem::path& file);

}  // namespace spancal
