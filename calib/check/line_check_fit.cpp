#include "calib/check/line_check_fit.hpp"

#include <ceres/ceres.h>
#include <ceres/normal_prior.h>
#include <ceres/rotation.h>

#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>
#include <memory>

#include "calib/check/check_common.hpp"
#include "calib/core/error.hpp"
#include "calib/line/bar_costs.hpp"
#include "calib/optim/covariance.hpp"
#include "calib/optim/solver_options.hpp"
#include "calib/optim/subspace_manifold.hpp"

namespace spancal::check_detail {

Spectrum determinedDirections(const Mat6& A) {
  const Eigen::SelfAdjointEigenSolver<Mat6> es(A);
  const Eigen::Matrix<double, 6, 1>& l = es.eigenvalues();
  const double lmax = l.maxCoeff();
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < 6; ++i)
    if (lmax > 0 && l(i) > kRankTolerance * lmax && l(i) > 1e-12) keep.push_back(i);
  Spectrum s;
  s.vectors.resize(6, static_cast<Eigen::Index>(keep.size()));
  s.values.resize(static_cast<Eigen::Index>(keep.size()));
  for (size_t k = 0; k < keep.size(); ++k) {
    s.vectors.col(static_cast<Eigen::Index>(k)) = es.eigenvectors().col(keep[k]);
    s.values(static_cast<Eigen::Index>(k)) = l(keep[k]);
  }
  return s;
}

namespace {

// The prior information on every z while the covariance is formed (line_check_fit.hpp).
constexpr double kPriorInformation = 1e-8;

// A camera's residual through its whitened change (blocks z, bar5, roll, lin, dist, scale):
// T_base_cam = (exp([δθ]×) R_committed, t_committed + δt), δ = L z (calib/core/extrinsics.hpp's
// convention), then bar_costs.hpp's camera chain.
template <class Model>
struct BarChangeCost {
  Model model;
  std::array<double, 36> L{};  // row-major
  std::array<double, 9> R0{};  // committed rotation of T_base_cam, row-major
  std::array<double, 3> t0{};

  template <typename T, typename U>
  bool operator()(const T* z, const T* bar5, const T* roll, const U* lin, const U* dist,
                  const U* scale, T* r) const {
    T d[6], W[9], Rbc[9], tbc[3], R[9], t[3];
    for (size_t i = 0; i < 6; ++i) {
      d[i] = T(0);
      for (size_t j = 0; j < 6; ++j) d[i] += L[6 * i + j] * z[j];
    }
    ceres::AngleAxisToRotationMatrix(d, ceres::RowMajorAdapter3x3(W));
    for (size_t i = 0; i < 3; ++i) {
      for (size_t j = 0; j < 3; ++j)
        Rbc[3 * i + j] = W[3 * i] * R0[j] + W[3 * i + 1] * R0[3 + j] + W[3 * i + 2] * R0[6 + j];
      tbc[i] = t0[i] + d[3 + i];
    }
    cameraFromBar(Rbc, tbc, bar5, roll, R, t);
    return predictBarPoint(model, lin, dist, scale, R, t, r);
  }
  static ceres::CostFunction* Create(const Model& model, const Mat6& L, const Pose& T) {
    BarChangeCost c{model};
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) c.L[static_cast<size_t>(6 * i + j)] = L(i, j);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) c.R0[static_cast<size_t>(3 * i + j)] = T.linear()(i, j);
      c.t0[static_cast<size_t>(i)] = T.translation()(i);
    }
    return new BarChainCostFunction<BarChangeCost, 6, 5, 1>(c);
  }
};

// The free fit's problem: its blocks, and the steps of fitFreeChanges.
class FreeFitProblem {
 public:
  FreeFitProblem(const BarTarget& target, const std::vector<TargetView>& views,
                 const std::map<std::string, FreeFitCamera>& cameras,
                 const std::vector<BarPlacement>& bars);
  // A_c of every free camera at the current values. Throws SolveError when the covariance
  // cannot be formed even with the prior.
  std::map<std::string, Mat6> information();
  // Steps each free z along its determined directions only (none: held).
  void restrictSteps(const std::map<std::string, Spectrum>& start);
  void solve();
  // Every direction of every free z estimated again.
  void release();
  void residualShares(FreeFitResult& out);
  Vec6 z(const std::string& camera) const {
    return Eigen::Map<const Vec6>(cams_.at(camera).z.data());
  }

 private:
  struct Camera {
    std::string name;
    const FreeFitCamera* spec = nullptr;
    std::array<double, 6> z{};
    std::array<double, 5> lin{}, dist{};
    std::unique_ptr<ceres::LossFunction> loss;  // the camera's weight²
  };
  struct Bar {
    std::array<double, 5> bar5{};
    double roll = 0;
  };
  std::map<std::string, Camera> cams_;  // map nodes: the blocks' addresses are stable
  std::map<int, Bar> bars_;
  double scale_ = 1;
  std::vector<ceres::ResidualBlockId> image_;  // one per bar point, in the order of the views
  std::vector<const Camera*> image_camera_;
  std::unique_ptr<ceres::Problem> problem_;  // last: destroyed before the blocks and losses
};

FreeFitProblem::FreeFitProblem(const BarTarget& target, const std::vector<TargetView>& views,
                               const std::map<std::string, FreeFitCamera>& cameras,
                               const std::vector<BarPlacement>& bars) {
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // Camera::loss owns them
  problem_ = std::make_unique<ceres::Problem>(po);
  for (const auto& [name, spec] : cameras) {
    Camera& c = cams_[name];
    c.name = name;
    c.spec = &spec;
    c.lin = spec.intrinsics->linearArray();
    c.dist = spec.intrinsics->dist.asArray();
    c.loss = std::make_unique<ceres::ScaledLoss>(nullptr, spec.weight * spec.weight,
                                                 ceres::TAKE_OWNERSHIP);
  }
  for (const auto& b : bars)
    bars_[b.placement] = {{b.first.x(), b.first.y(), b.first.z(), b.alpha, b.beta}, b.roll};
  for (const auto& v : views) {
    Camera& c = cams_.at(v.camera);
    Bar& b = bars_.at(v.placement);
    for (const auto& p : v.circles) {
      const CirclePoint cp =
          circlePoint(target.position(p.id), 0, target.diameter(p.id), p.centre_px);
      image_.push_back(problem_->AddResidualBlock(
          barCost<BarChangeCost>(BarModel::DiscFast, cp, c.spec->L, c.spec->committed),
          c.loss.get(), c.z.data(), b.bar5.data(), &b.roll, c.lin.data(), c.dist.data(), &scale_));
      image_camera_.push_back(&c);
    }
  }
  // Held: the committed camera models, the bar as specified, the base camera.
  for (auto& [name, c] : cams_) {
    if (!problem_->HasParameterBlock(c.z.data())) continue;
    problem_->SetParameterBlockConstant(c.lin.data());
    problem_->SetParameterBlockConstant(c.dist.data());
    if (!c.spec->free) problem_->SetParameterBlockConstant(c.z.data());
  }
  if (problem_->HasParameterBlock(&scale_)) problem_->SetParameterBlockConstant(&scale_);
}

std::map<std::string, Mat6> FreeFitProblem::information() {
  std::vector<ceres::ResidualBlockId> priors;
  CovarianceRequest req;
  std::vector<std::string> names;
  const ceres::Matrix S = std::sqrt(kPriorInformation) * ceres::Matrix::Identity(6, 6);
  for (auto& [name, c] : cams_)
    if (c.spec->free && problem_->HasParameterBlock(c.z.data())) {
      priors.push_back(problem_->AddResidualBlock(new ceres::NormalPrior(S, ceres::Vector::Zero(6)),
                                                  nullptr, c.z.data()));
      req.blocks.push_back(c.z.data());
      names.push_back(name);
    }
  CovarianceResult C;
  try {
    C = normalEquationCovariance(*problem_, req, "rig check (method L)");
  } catch (const SolveError&) {
    for (auto id : priors) problem_->RemoveResidualBlock(id);
    throw;
  }
  for (auto id : priors) problem_->RemoveResidualBlock(id);
  std::map<std::string, Mat6> out;
  for (size_t k = 0; k < names.size(); ++k) {
    const Eigen::SelfAdjointEigenSolver<Mat6> es(Mat6(C.block(k, k)));
    const Mat6 A = es.eigenvectors() * es.eigenvalues().cwiseInverse().asDiagonal() *
                       es.eigenvectors().transpose() -
                   kPriorInformation * Mat6::Identity();
    out[names[k]] = 0.5 * (A + A.transpose());
  }
  return out;
}

void FreeFitProblem::restrictSteps(const std::map<std::string, Spectrum>& start) {
  for (const auto& [name, s] : start) {
    double* z = cams_.at(name).z.data();
    if (s.values.size() == 0)
      problem_->SetParameterBlockConstant(z);
    else if (s.values.size() < 6)
      problem_->SetManifold(z, new SubspaceManifold(s.vectors));
  }
}

void FreeFitProblem::release() {
  for (auto& [name, c] : cams_)
    if (c.spec->free && problem_->HasParameterBlock(c.z.data())) {
      if (problem_->HasManifold(c.z.data())) problem_->SetManifold(c.z.data(), nullptr);
      problem_->SetParameterBlockVariable(c.z.data());
    }
}

void FreeFitProblem::solve() {
  // Dogleg takes the Gauss–Newton step inside its trust region (a moved camera starts tens of
  // committed σ away); it stops when an iteration lowers the cost by < 1e-9 of it, as the
  // Gauss–Newton it replaces did (the display rolls converge only linearly, line_bundle.cpp).
  AdjustmentOptions ao = jointAdjustment(50);
  ao.trust_region = ceres::DOGLEG;
  ao.function_tolerance = 1e-9;
  ceres::Solver::Summary summary;
  ceres::Solve(ao.solverOptions(), problem_.get(), &summary);
}

void FreeFitProblem::residualShares(FreeFitResult& out) {
  // The weighted Jacobian in every free direction (z and bars) at the minimum.
  ceres::Problem::EvaluateOptions eo;
  for (auto& [name, c] : cams_)
    if (problem_->HasParameterBlock(c.z.data()) && !problem_->IsParameterBlockConstant(c.z.data()))
      eo.parameter_blocks.push_back(c.z.data());
  for (auto& [pl, b] : bars_) {
    eo.parameter_blocks.push_back(b.bar5.data());
    eo.parameter_blocks.push_back(&b.roll);
  }
  eo.residual_blocks = image_;
  std::vector<double> r;
  ceres::CRSMatrix J;
  problem_->Evaluate(eo, nullptr, &r, nullptr, &J);
  Eigen::MatrixXd Jd = Eigen::MatrixXd::Zero(J.num_rows, J.num_cols);
  for (int row = 0; row < J.num_rows; ++row)
    for (int i = J.rows[static_cast<size_t>(row)]; i < J.rows[static_cast<size_t>(row) + 1]; ++i)
      Jd(row, J.cols[static_cast<size_t>(i)]) = J.values[static_cast<size_t>(i)];
  const Eigen::VectorXd h = rowLeverage(Jd);
  for (size_t k = 0; k < image_.size(); ++k) {
    const Camera& c = *image_camera_[k];
    const double w = c.spec->weight;
    out.ssr_px2[c.name] += (r[2 * k] * r[2 * k] + r[2 * k + 1] * r[2 * k + 1]) / (w * w);
    out.leverage[c.name] +=
        h(static_cast<Eigen::Index>(2 * k)) + h(static_cast<Eigen::Index>(2 * k + 1));
  }
}

}  // namespace

FreeFitResult fitFreeChanges(const BarTarget& target, const std::vector<TargetView>& views,
                             const std::map<std::string, FreeFitCamera>& cameras,
                             const std::vector<BarPlacement>& bars) {
  FreeFitProblem p(target, views, cameras, bars);
  FreeFitResult out;
  try {
    std::map<std::string, Spectrum> start;
    for (const auto& [name, A] : p.information()) start[name] = determinedDirections(A);
    p.restrictSteps(start);
    p.solve();
    p.release();
    out.information = p.information();
  } catch (const SolveError&) {  // not formed: the cameras' changes are not judged
    out.information.clear();
  }
  for (const auto& [name, c] : cameras)
    if (c.free) out.z[name] = p.z(name);
  p.residualShares(out);
  return out;
}

}  // namespace spancal::check_detail
