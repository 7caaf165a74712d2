// The rig check after a calibration that refined the intrinsics (issue 19): the check holds the
// committed camera models and tests against the committed covariance given them, so that an
// unmoved rig checked with the rig's own (1σ-off) intrinsics files holds with d² near χ²(6)'s
// mean and a moved camera is named; intrinsics files that differ from the committed models,
// and a committed file without the conditional covariance, are reported.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "calib/check/check_inputs.hpp"
#include "calib/check/rig_check.hpp"
#include "calib/io/extrinsics_file.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "support/temp_dir.hpp"

namespace spancal {
namespace {

constexpr double kNoisePx = 0.005;
constexpr int kCalibrationPlacements = 8, kChecks = 12;
// 1σ of a good separate intrinsics calibration (fx fy cx cy skew k1 k2 p1 p2 k3), the set the
// rendered studies state (bench/support/drawn_inputs.hpp).
constexpr std::array<double, 10> kSigma = {0.3, 0.3, 0.3, 0.3, 0, 0.001, 0, 0.0002, 0.0002, 0};

struct RefinedRig {
  RodSimulation sim;
  std::vector<NamedCamera> files;  // the rig's intrinsics files: the truth off by 1σ draws
  ExtrinsicsSolution committed;    // solved from them with the tolerances stated
};

// A 3-camera rig calibrated on 8 attitude-varied placements with intrinsics files drawn from
// their stated 1σ around the truth, refined by the solve; kChecks further placements follow.
RefinedRig makeRefinedRig(uint64_t seed) {
  RodSimOptions o;
  o.cameras = 3;
  o.placements = kCalibrationPlacements + kChecks;
  o.seed = seed;
  o.tilt_max_deg = 3;  // attitude-varied: the intrinsics are observable
  RefinedRig r;
  r.sim = simulateRodRig(o);
  simulateRodObservations(r.sim.input, r.sim.truth, CentreModel::AreaCentroid, kNoisePx,
                          seed * 31 + 7);
  std::mt19937_64 rng(seed * 131);
  std::normal_distribution<double> N;
  RodInput calib = r.sim.input;
  calib.views.clear();
  for (const auto& v : r.sim.input.views)
    if (v.placement < kCalibrationPlacements) calib.views.push_back(v);
  IntrinsicsCovariance C = IntrinsicsCovariance::Zero();
  for (size_t i = 0; i < 10; ++i) {
    const auto d = static_cast<Eigen::Index>(i);
    C(d, d) = kSigma[i] * kSigma[i];
  }
  for (auto& c : calib.cameras) {
    CameraIntrinsics& K = c.intrinsics;
    double* value[10] = {&K.fx,      &K.fy,      &K.cx,      &K.cy,      &K.skew,
                         &K.dist.k1, &K.dist.k2, &K.dist.p1, &K.dist.p2, &K.dist.k3};
    for (size_t i = 0; i < 10; ++i) *value[i] += kSigma[i] * N(rng);
    calib.uncertainty.intrinsics.push_back(C);
  }
  r.files = calib.cameras;
  r.committed = solveRodJoint(calib).extrinsics;
  return r;
}

// One-placement check k of the rig, with the rig's files as its cameras' intrinsics.
RodInput checkInput(const RefinedRig& r, int k) {
  RodInput in = r.sim.input;
  in.cameras = r.files;
  in.views.clear();
  for (const auto& v : r.sim.input.views)
    if (v.placement == kCalibrationPlacements + k) in.views.push_back(v);
  return in;
}

std::vector<double> sigmas(const RodInput& in) {
  return std::vector<double>(in.views.size(), kNoisePx);
}

// d² of every non-base camera over the rig's checks, the check holding the cameras it is given.
std::vector<double> unmovedD2(const RefinedRig& r, const ExtrinsicsSolution& committed,
                              bool committed_models, int* holds = nullptr) {
  std::vector<double> d2;
  for (int k = 0; k < kChecks; ++k) {
    RodInput in = checkInput(r, k);
    if (committed_models) in.cameras = checkIntrinsics(in.cameras, committed).cameras;
    const RigCheck c = checkRodRig(in, sigmas(in), committed);
    if (holds) *holds += c.verdict == CheckVerdict::Holds;
    for (const auto& cc : c.cameras)
      if (cc.change_determined) d2.push_back(cc.mahalanobis * cc.mahalanobis);
  }
  return d2;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / static_cast<double>(v.size());
}

TEST(RefinedCheck, UnmovedRigHoldsWithTheCommittedModels) {
  const RefinedRig r = makeRefinedRig(11);
  for (const auto& c : r.committed.cameras) {
    ASSERT_TRUE(c.intrinsics_refined) << c.camera;
    if (c.camera == r.committed.base_camera) continue;
    ASSERT_TRUE(c.has_covariance_given_intrinsics) << c.camera;
    // Holding the intrinsics removes their share: the conditional is smaller in every direction.
    const Eigen::Matrix<double, 6, 6> D = c.covariance - c.covariance_given_intrinsics;
    using Solver = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>>;
    EXPECT_GT(Solver(D).eigenvalues().minCoeff(), -1e-12 * c.covariance.norm()) << c.camera;
    EXPECT_LT(c.covariance_given_intrinsics.trace(), 0.9 * c.covariance.trace()) << c.camera;
  }
  int holds = 0;
  const std::vector<double> d2 = unmovedD2(r, r.committed, true, &holds);
  ASSERT_EQ(d2.size(), 2u * kChecks);
  EXPECT_EQ(holds, kChecks);
  // χ²(6): mean 6, the mean of 24 draws has 1σ 0.7.
  EXPECT_GT(mean(d2), 3.5);
  EXPECT_LT(mean(d2), 9.0);

  // The same checks with the rig's own files held: the 1σ-off intrinsics make every camera
  // look moved (the 150 of 150), which is why the check takes the committed models.
  EXPECT_GT(mean(unmovedD2(r, r.committed, false)), 5 * mean(d2));
  // Against the marginal covariance (a file older than the field) d² is too small: the
  // intrinsics' share is counted although the check holds them.
  ExtrinsicsSolution old = r.committed;
  for (auto& c : old.cameras) c.has_covariance_given_intrinsics = false;
  EXPECT_LT(mean(unmovedD2(r, old, true)), 0.8 * mean(d2));
}

TEST(RefinedCheck, MovedCameraIsNamed) {
  const RefinedRig r = makeRefinedRig(12);
  ExtrinsicsSolution moved = r.committed;
  // The committed file says cam3 is where it was; the rig now has it 0.05 mm / 10″ away.
  Pose& T = moved.cameras[2].T_base_cam;
  T.linear() = Eigen::AngleAxisd(10.0 / kRadToArcsec, Eigen::Vector3d::UnitY()) * T.linear();
  T.translation() += Eigen::Vector3d(0.05, 0, 0);
  RodInput in = checkInput(r, 0);
  in.cameras = checkIntrinsics(in.cameras, moved).cameras;
  const RigCheck c = checkRodRig(in, sigmas(in), moved);
  EXPECT_EQ(c.verdict, CheckVerdict::Moved) << c.summary;
  const std::string cam3 = moved.cameras[2].camera;
  EXPECT_EQ(c.cameras[2].verdict, CheckVerdict::Moved) << c.cameras[2].message;
  EXPECT_NE(c.summary.find(cam3 + " moved"), std::string::npos) << c.summary;
  EXPECT_EQ(c.cameras[1].verdict, CheckVerdict::Holds) << c.cameras[1].message;
}

TEST(RefinedCheck, DifferingIntrinsicsFilesAreReported) {
  const RefinedRig r = makeRefinedRig(13);
  // The rig's files are 1σ off the refined models: every camera is named, with its largest
  // difference, and the check's cameras carry the committed models.
  const CheckIntrinsics ci = checkIntrinsics(r.files, r.committed);
  ASSERT_EQ(ci.notes.size(), r.files.size());
  for (size_t k = 0; k < r.files.size(); ++k) {
    const std::string& name = r.files[k].name;
    EXPECT_EQ(ci.notes[k].rfind(name + ": ", 0), 0u) << ci.notes[k];
    EXPECT_NE(ci.notes[k].find("differ from the committed camera model"), std::string::npos);
    EXPECT_NE(ci.notes[k].find("uses the committed model"), std::string::npos);
    const double d =
        projectionDifferencePx(r.committed.cameras[k].intrinsics, r.files[k].intrinsics);
    char figure[32];
    std::snprintf(figure, sizeof figure, "up to %.3f px", d);
    EXPECT_NE(ci.notes[k].find(figure), std::string::npos) << ci.notes[k];
    EXPECT_EQ(ci.cameras[k].intrinsics.fx, r.committed.cameras[k].intrinsics.fx);
  }
  // Files equal to the committed models: nothing to say.
  std::vector<NamedCamera> same = r.files;
  for (size_t k = 0; k < same.size(); ++k) same[k].intrinsics = r.committed.cameras[k].intrinsics;
  EXPECT_TRUE(checkIntrinsics(same, r.committed).notes.empty());
  // One file off in fx only: that camera, "fx", the two values.
  same[1].intrinsics.fx += 0.5;
  const CheckIntrinsics one = checkIntrinsics(same, r.committed);
  ASSERT_EQ(one.notes.size(), 1u);
  EXPECT_EQ(one.notes[0].rfind(same[1].name + ": ", 0), 0u) << one.notes[0];
  EXPECT_NE(one.notes[0].find("most: fx"), std::string::npos) << one.notes[0];
  // A committed solution without models: the session's files are used, and the note says so.
  ExtrinsicsSolution bare = r.committed;
  for (auto& c : bare.cameras) c.intrinsics = CameraIntrinsics{};
  const CheckIntrinsics none = checkIntrinsics(r.files, bare);
  ASSERT_EQ(none.notes.size(), 1u);
  EXPECT_NE(none.notes[0].find("carries no camera model"), std::string::npos) << none.notes[0];
  EXPECT_EQ(none.cameras[1].intrinsics.fx, r.files[1].intrinsics.fx);
}

TEST(RefinedCheck, CommittedFileCarriesTheModelsAndTheConditionalCovariance) {
  const RefinedRig r = makeRefinedRig(14);
  testing::TempDir dir;
  writeExtrinsics(dir.path(), r.committed, {"s", "2026-01-01T00:00:00Z", 1});
  const ExtrinsicsSolution back = readExtrinsicsJson(dir.path() / kExtrinsicsJson);
  ASSERT_EQ(back.cameras.size(), r.committed.cameras.size());
  for (size_t k = 0; k < back.cameras.size(); ++k) {
    const auto &a = r.committed.cameras[k], &b = back.cameras[k];
    EXPECT_TRUE(b.intrinsics_refined);
    EXPECT_LT(projectionDifferencePx(a.intrinsics, b.intrinsics), 1e-9) << b.camera;
    EXPECT_EQ(b.has_covariance_given_intrinsics, a.has_covariance_given_intrinsics);
    EXPECT_LT((a.covariance_given_intrinsics - b.covariance_given_intrinsics).norm(),
              1e-12 + 1e-9 * a.covariance_given_intrinsics.norm());
  }
  // The check of the file read back, the session's files equal to its models: nothing to say.
  std::vector<NamedCamera> files = r.files;
  for (size_t k = 0; k < files.size(); ++k) files[k].intrinsics = back.cameras[k].intrinsics;
  const CheckIntrinsics ci = checkIntrinsics(files, back);
  EXPECT_TRUE(ci.notes.empty());
  RodInput in = checkInput(r, 0);
  in.cameras = ci.cameras;
  EXPECT_TRUE(checkRodRig(in, sigmas(in), back).notes.empty());

  // A file written before the field: still read, tested against the marginal covariance, and
  // the check says so.
  nlohmann::json j;
  std::ifstream(dir.path() / kExtrinsicsJson) >> j;
  for (auto& c : j["cameras"]) c.erase("covariance_given_intrinsics");
  std::ofstream(dir.path() / kExtrinsicsJson) << j.dump(2);
  const ExtrinsicsSolution old = readExtrinsicsJson(dir.path() / kExtrinsicsJson);
  const RigCheck c = checkRodRig(in, sigmas(in), old);
  ASSERT_EQ(c.notes.size(), 1u);
  EXPECT_NE(c.notes[0].find("marginal covariance"), std::string::npos) << c.notes[0];
  EXPECT_NE(c.notes[0].find(old.cameras[1].camera), std::string::npos) << c.notes[0];
}

}  // namespace
}  // namespace spancal
