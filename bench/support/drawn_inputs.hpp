#pragma once
// What the studies with real-rig inputs share (study_rod_tolerances, study_line_tolerances and
// the observability studies; docs/accuracy.md, issue 12): the stated tolerances of the inputs,
// drawing the inputs as given from them, the accumulated error of camera 2 against its predicted
// 1σ and its table, and a session's detections with the true centroid of every circle, which the
// tolerance studies keep in a cache file so that a solver change is re-measured on the same
// detections without rendering again.
#include <Eigen/Core>
#include <array>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "calib/core/camera.hpp"
#include "calib/core/pose.hpp"
#include "calib/optim/covariance.hpp"
#include "calib/optim/observation.hpp"

#include "bench/support/command_line.hpp"

namespace spancal::study {

// 1σ of each intrinsic in IntrinsicsCovariance's order (fx fy cx cy skew k1 k2 p1 p2 k3); 0: the
// value is held exactly.
using IntrinsicsSigma = std::array<double, 10>;

// Method R's stated tolerances: a good separate intrinsics calibration, drilled pins (the rod's
// group offsets), a plate (its scale).
inline constexpr IntrinsicsSigma kRodIntrinsicsSigma = {0.3,   0.3, 0.3,    0.3,    0,
                                                        0.001, 0,   0.0002, 0.0002, 0};
inline constexpr double kRodOffsetSigmaMm = 0.02;
inline constexpr double kRodPlateScaleSigma = 1e-4;
// Method L's: a good separate calibration of the paper's 35 mm cameras (f ≈ 5934 px; the same
// relative focal 1σ as method R's, 2·10⁻⁴), skew and k2 held; the display's pixel pitch to 10⁻⁴.
inline constexpr IntrinsicsSigma kLineIntrinsicsSigma = {1.0, 1.0, 1.0, 1.0, 0, 0.005, 0, 0, 0, 0};
inline constexpr double kLineSpacingSigma = 1e-4;

// The diagonal covariance of independent intrinsics with these 1σ.
IntrinsicsCovariance diagonalCovariance(const IntrinsicsSigma& sigma);
// Adds sigma_i · N(0, 1) to each intrinsic with sigma_i > 0, in the covariance's order (one draw
// each, from `rng` through `normal`, so later draws continue the same sequence).
void drawIntrinsics(CameraIntrinsics& K, const IntrinsicsSigma& sigma, std::mt19937_64& rng,
                    std::normal_distribution<double>& normal);

// Camera 2's pose error against its predicted covariance, accumulated over sessions: RMS of the
// rotation (arcsec) and translation (mm) error and of the predicted 1σ (trace of each 3×3 block).
struct PoseErrorAcc {
  double rot2 = 0, tr2 = 0, prot2 = 0, ptr2 = 0;
  int n = 0, refused = 0;  // refused: the model-fit gate's refusals
  void add(const Pose& truth, const Pose& est, const Matrix6d& C);
  void addPredicted(const Matrix6d& C);  // a bound: no estimate
  double rot() const;
  double tr() const;
  double prot() const;
  double ptr() const;
};
// The table of both tolerance studies, one row per configuration (a key containing "CRB" is a
// bound: predicted columns only).
void printPoseErrorTable(const std::map<std::string, PoseErrorAcc>& acc);

// One session's detections with the true area centroid of every detected circle.
struct Detected {
  std::vector<TargetView> views;
  std::vector<std::vector<Eigen::Vector2d>> truth;  // per view, per circle
};

// Detection error against the truth: Σ error², Σ the detector's predicted σ² and the count of
// coordinates (2 per circle).
struct DetectionErrorSums {
  double error_ss = 0, predicted_ss = 0;
  long n = 0;
  void add(const Detected& d);
  void add(const DetectionErrorSums& o);
  double errorRms() const;      // px per axis (0 when empty)
  double predictedRms() const;  // px per axis (0 when empty)
};

// The tolerance studies' run options: --cache DIR keeps each session's detections (and the true
// centroids) in DIR/session_N.txt and reads them back when present; --first N starts at session
// N (to split the rendering over processes); --render-only stops after detection; --diag prints
// per-session figures on stderr.
struct SessionRunOptions {
  std::string cache;
  int first = 0;
  bool render_only = false, diag = false;
};
CommandLine& addSessionRunOptions(CommandLine& cl, SessionRunOptions& o);

// The sessions' detections kept in dir/session_N.txt (no directory: nothing is kept). A file:
// "views N", then per view "view placement [group] camera circles" and a line per circle
// "id u v sigma area true_u true_v"; with_group: method R's views carry their pin group.
class SessionCache {
 public:
  SessionCache(std::string dir, bool with_group) : dir_(std::move(dir)), with_group_(with_group) {}
  // False (d unspecified) without a directory, or when the file is missing or not in that form.
  bool read(int session, Detected& d) const;
  // Written to the file's name + ".tmp", then renamed over it.
  void write(int session, const Detected& d) const;

 private:
  std::string path(int session) const;
  std::string dir_;
  bool with_group_ = false;
};

}  // namespace spancal::study
