// The result record's joint covariance (calib/pipeline/result_records.cpp, issue 19 item 1):
// built by both methods from synthetic centres, with the inputs refined under a stated 1σ and
// with exact inputs. Its diagonal blocks are the record's own per-camera 6×6 (T_base_cam) and
// 10×10 (intrinsics) blocks, it is symmetric and positive semi-definite, it names the rod
// offsets and target scale it estimated, it correlates the cameras (the cross blocks the
// per-camera blocks lack), and it survives the JSON round trip.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "calib/io/result_record.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/pipeline/result_records.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/rod/rod_solver.hpp"

namespace spancal {
namespace {

// A session that only names what the record copies (no folder on disk: no fingerprint).
Session sessionOf(Method m, const std::vector<NamedCamera>& cams) {
  Session s;
  s.dir = "/nonexistent/joint-covariance";
  s.id = "joint";
  s.method = m;
  s.base_camera = cams.front().name;
  for (const auto& c : cams)
    s.cameras.emplace_back(c.name, "intrinsics_" + c.name + ".yaml", c.intrinsics);
  return s;
}

SessionDetections detectionsOf(const std::vector<TargetView>& views) {
  SessionDetections d;
  for (const auto& v : views)
    d.push_back({v.placement,
                 v.camera,
                 "",
                 "images/p" + std::to_string(v.placement) + v.camera + ".png",
                 {true, "", v.circles, std::nullopt}});
  return d;
}

IntrinsicsCovariance diagonal(const std::array<double, 10>& sigma) {
  IntrinsicsCovariance C = IntrinsicsCovariance::Zero();
  for (int i = 0; i < 10; ++i)
    C(i, i) = sigma[static_cast<size_t>(i)] * sigma[static_cast<size_t>(i)];
  return C;
}

double relativeDifference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(b.norm(), 1e-300);
}

// What every record's joint covariance must be; `scalars`: the blocks of one row expected;
// `correlated`: whether cam2 and cam3 share anything estimated (placements, refined inputs).
void expectWhole(const ResultRecord& r, const std::vector<std::string>& scalars,
                 bool correlated = true) {
  const JointCovariance& J = r.joint_covariance;
  ASSERT_FALSE(J.empty());
  ASSERT_EQ(J.matrix.rows(), static_cast<Eigen::Index>(J.parameters.size()));
  EXPECT_EQ((J.matrix - J.matrix.transpose()).cwiseAbs().maxCoeff(), 0.0);
  // Positive semi-definite on the correlation scale (rows of held components are zero).
  std::vector<int> live;
  for (int i = 0; i < J.matrix.rows(); ++i)
    if (J.matrix(i, i) > 0) live.push_back(i);
  Eigen::MatrixXd R(live.size(), live.size());
  for (size_t i = 0; i < live.size(); ++i)
    for (size_t k = 0; k < live.size(); ++k)
      R(i, k) = J.matrix(live[i], live[k]) /
                std::sqrt(J.matrix(live[i], live[i]) * J.matrix(live[k], live[k]));
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(R);
  EXPECT_GT(es.eigenvalues().minCoeff(), -1e-9);
  int poses = 0;
  for (const auto& c : r.solution.cameras) {
    const std::string pose = poseBlockName(c.camera), intr = intrinsicsBlockName(c.camera);
    if (c.camera == r.solution.base_camera) {
      EXPECT_LT(J.find(pose), 0) << "the base camera is exact";
    } else {
      ++poses;
      ASSERT_EQ(J.blockSize(pose), 6) << pose;
      EXPECT_LT(relativeDifference(J.block(pose, pose), c.covariance), 1e-9) << pose;
    }
    if (c.intrinsics_refined) {
      ASSERT_EQ(J.blockSize(intr), 10) << intr;
      EXPECT_LT(relativeDifference(J.block(intr, intr), c.intrinsics_covariance), 1e-9) << intr;
    } else {
      EXPECT_LT(J.find(intr), 0) << intr << " was not estimated";
    }
  }
  EXPECT_EQ(poses + 0, static_cast<int>(r.solution.cameras.size()) - 1);
  for (const auto& s : scalars) {
    ASSERT_EQ(J.blockSize(s), 1) << s;
    EXPECT_GT(J.block(s, s)(0, 0), 0) << s;
  }
  // Two non-base cameras calibrated through shared placements or shared refined inputs are
  // correlated; with neither (method L, each paired with the exact base alone) they are not.
  const std::string a = poseBlockName(r.solution.cameras[1].camera),
                    b = poseBlockName(r.solution.cameras[2].camera);
  const Eigen::MatrixXd Cab = J.block(a, b), Caa = J.block(a, a), Cbb = J.block(b, b);
  double largest = 0;
  for (int i = 0; i < 6; ++i)
    for (int k = 0; k < 6; ++k)
      largest = std::max(largest, std::abs(Cab(i, k)) / std::sqrt(Caa(i, i) * Cbb(k, k)));
  std::printf("joint covariance: %zu rows, largest correlation between %s and %s %.3f\n",
              J.parameters.size(), a.c_str(), b.c_str(), largest);
  if (correlated)
    EXPECT_GT(largest, 0.1);
  else
    EXPECT_LT(largest, 1e-6);
  // Written and read back to the bit.
  const ResultRecord back = resultRecordFromJson(resultRecordToJson(r), "solution.json");
  EXPECT_EQ(back.joint_covariance.matrix, J.matrix);
  ASSERT_EQ(back.joint_covariance.parameters.size(), J.parameters.size());
  for (size_t i = 0; i < J.parameters.size(); ++i) {
    EXPECT_EQ(back.joint_covariance.parameters[i].block, J.parameters[i].block);
    EXPECT_EQ(back.joint_covariance.parameters[i].component, J.parameters[i].component);
    EXPECT_EQ(back.joint_covariance.parameters[i].unit, J.parameters[i].unit);
  }
}

RodPipelineResult rodResult(bool uncertain) {
  RodSimOptions o;
  o.cameras = 3;
  o.placements = 4;
  o.seed = 23;
  RodSimulation sim = simulateRodRig(o);
  simulateRodObservations(sim.input, sim.truth, CentreModel::AreaCentroid, 0.05, 2301);
  RodPipelineResult res;
  res.input = sim.input;
  std::vector<TargetView> seen;
  for (const auto& v : res.input.views)
    if (v.circles.size() >= 6) seen.push_back(v);
  res.input.views = seen;
  if (uncertain) {
    RodUncertainty& u = res.input.uncertainty;
    for (size_t k = 0; k < res.input.cameras.size(); ++k)
      u.intrinsics.push_back(diagonal({0.3, 0.3, 0.3, 0.3, 0, 0.001, 0, 0.0002, 0.0002, 0}));
    u.group_offset_sigma_mm.assign(res.input.rod.group_offsets_mm.size(), 0.02);
    u.group_offset_sigma_mm[0] = 0;
    u.plate_scale_sigma = 1e-4;
  }
  res.detections = detectionsOf(res.input.views);
  res.joint = solveRodJoint(res.input);
  return res;
}

std::vector<NamedCamera> camerasOf(const RodInput& in) {
  std::vector<NamedCamera> c;
  for (const auto& k : in.cameras) c.push_back({k.name, k.intrinsics});
  return c;
}

TEST(ResultRecords, MethodRJointCovarianceHoldsThePerCameraBlocks) {
  for (const bool uncertain : {true, false}) {
    SCOPED_TRACE(uncertain ? "inputs with a 1σ" : "exact inputs");
    const RodPipelineResult res = rodResult(uncertain);
    const ResultRecord r = rodResultRecord(sessionOf(Method::R, camerasOf(res.input)), res, false,
                                           CentreModel::AreaCentroid);
    std::vector<std::string> scalars;
    if (uncertain) {
      scalars.push_back(kTargetScaleBlock);
      for (size_t g = 1; g < res.input.rod.group_offsets_mm.size(); ++g)
        scalars.push_back(rodOffsetBlockName(static_cast<int>(g)));
    }
    expectWhole(r, scalars);
    EXPECT_EQ(r.joint_covariance.parameters.size(), 12 + (uncertain ? 30 + scalars.size() : 0));
  }
}

TEST(ResultRecords, MethodLJointCovarianceHoldsThePerCameraBlocks) {
  LineSimConfig cfg;
  cfg.cameras = paperRig(true);
  cfg.target.camera_ranges["cam3"] = {11, 20};
  cfg.placements = 16;
  cfg.seed = 52;
  cfg.noise_px = 0.02;
  cfg.evaluation_placements = 0;
  const LineSimSession sim = simulateLineSession(cfg);
  for (const bool uncertain : {true, false}) {
    SCOPED_TRACE(uncertain ? "inputs with a 1σ" : "exact inputs");
    LinePipelineResult res;
    res.input = sim.input;
    if (uncertain) {
      for (const auto& c : res.input.cameras)
        res.input.uncertainty.intrinsics[c.name] = diagonal({1, 1, 1, 1, 0, 0.005, 0, 0, 0, 0});
      res.input.uncertainty.spacing_scale_sigma = 1e-4;
    }
    res.detections = detectionsOf(res.input.views);
    res.report = solveLineDetailed(res.input);
    const ResultRecord r = lineResultRecord(sessionOf(Method::L, res.input.cameras), res, false);
    // cam2 and cam3 see disjoint placements, each with the base camera: only the refined
    // inputs (the base camera's intrinsics, the bar's scale) correlate them.
    expectWhole(
        r, uncertain ? std::vector<std::string>{kTargetScaleBlock} : std::vector<std::string>{},
        uncertain);
    EXPECT_EQ(r.joint_covariance.parameters.size(), 12u + (uncertain ? 31u : 0u));
  }
}

}  // namespace
}  // namespace spancal
