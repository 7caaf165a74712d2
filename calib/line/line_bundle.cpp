#include "calib/line/line_bundle.hpp"

#include <ceres/ceres.h>

#include <cmath>
#include <memory>
#include <set>

#include "calib/core/error.hpp"
#include "calib/line/bar_costs.hpp"
#include "calib/optim/adjustment_covariance.hpp"
#include "calib/optim/pose_math.hpp"
#include "calib/optim/prior_costs.hpp"
#include "calib/optim/reprojection_costs.hpp"
#include "calib/optim/solver_options.hpp"
#include "calib/optim/weighted_passes.hpp"

namespace spancal {

namespace {

// The measurement model of a solve's options (bar_costs.hpp).
BarModel barModel(bool disc, DiscJacobian j) {
  if (!disc) return BarModel::Point;
  return j == DiscJacobian::Analytic ? BarModel::DiscFast : BarModel::DiscJets;
}

struct Built {
  std::unique_ptr<ceres::Problem> problem;
  std::unique_ptr<ceres::LossFunction> loss;        // image residuals; outlives problem
  std::map<std::string, Pose6> cams;                // non-base
  std::map<int, std::array<double, 5>> placements;  // used ones
  std::map<int, double> rolls;  // estimated with the disc-centroid model, else held constant
  std::vector<const TargetView*> views;  // used ones
  int observations = 0;
  // The inputs, always blocks (bar_costs.hpp): per camera lin, dist and the spacing scale, held
  // constant unless refined with priors (issue 12; input_blocks: started from InputStart); the
  // residual blocks of the images (and roll priors).
  bool input_blocks = false;
  std::map<std::string, std::array<double, 5>> lin, dist;
  std::unique_ptr<double> scale = std::make_unique<double>(1.0);  // stable address
  std::vector<ceres::ResidualBlockId> image_residuals;
};

// Where build() starts the inputs when they are blocks (the given values, or a previous pass).
struct InputStart {
  std::map<std::string, CameraIntrinsics> intrinsics;
  double scale = 1;
  double sigma_px = 0;  // > 0: image residuals weighted by 1/sigma_px²
};

std::array<double, 5> toBar5(const BarPlacement& b) {
  return {b.first.x(), b.first.y(), b.first.z(), b.alpha, b.beta};
}
BarPlacement fromBar5(int placement, const std::array<double, 5>& a, double roll = 0) {
  BarPlacement b;
  b.roll = roll;
  b.placement = placement;
  b.first = {a[0], a[1], a[2]};
  b.alpha = a[3];
  b.beta = a[4];
  return b;
}

// `exact`: replace each observation by the model's prediction (for the Cramer-Rao bound).
Built build(const BarTarget& target, const std::vector<NamedCamera>& cameras,
            const std::string& base, const std::vector<TargetView>& views,
            const std::map<std::string, Pose>& T_base_cam,
            const std::vector<BarPlacement>& placements, double huber_px, bool exact,
            BarModel model, double roll_prior_rad, const InputStart* inputs = nullptr) {
  const bool disc = model != BarModel::Point;
  std::map<std::string, const CameraIntrinsics*> intr;
  for (const auto& c : cameras) intr[c.name] = &c.intrinsics;
  if (!intr.count(base))
    throw InputError("method L: base camera " + base + " is not in the session");
  // Placements seen by two or more cameras.
  std::map<int, std::set<std::string>> seen;
  for (const auto& v : views) {
    if (!intr.count(v.camera))
      throw InputError("method L: view of placement " + std::to_string(v.placement) +
                       " names unknown camera " + v.camera);
    if (!v.circles.empty()) seen[v.placement].insert(v.camera);
  }
  Built b;
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // Built::loss owns it
  b.problem = std::make_unique<ceres::Problem>(po);
  std::map<int, const BarPlacement*> init;
  for (const auto& p : placements) init[p.placement] = &p;
  for (const auto& [pl, cams] : seen)
    if (cams.size() >= 2) {
      if (!init.count(pl))
        throw InputError("method L: no initial value for placement " + std::to_string(pl));
      b.placements[pl] = toBar5(*init[pl]);
      b.rolls[pl] = init[pl]->roll;
      // Weak prior on a display roll: the bias pattern alone hardly determines the roll at
      // the detection noise; the prior keeps it near a display facing the cameras.
      if (disc && roll_prior_rad > 0)
        b.image_residuals.push_back(b.problem->AddResidualBlock(
            ScalarPrior::Create(init[pl]->roll, roll_prior_rad), nullptr, &b.rolls[pl]));
    }
  for (const auto& c : cameras)
    if (c.name != base) {
      const auto it = T_base_cam.find(c.name);
      if (it == T_base_cam.end())
        throw SolveError("method L: camera " + c.name +
                         " shares no two placements with the cameras already placed");
      b.cams[c.name] = pose6FromPose(it->second);
    }
  if (huber_px > 0) b.loss = std::make_unique<ceres::HuberLoss>(huber_px);
  if (inputs && inputs->sigma_px > 0)
    b.loss = std::make_unique<ceres::ScaledLoss>(
        b.loss.release(), 1 / (inputs->sigma_px * inputs->sigma_px), ceres::TAKE_OWNERSHIP);
  ceres::LossFunction* loss = b.loss.get();
  b.input_blocks = inputs != nullptr;
  for (const auto& c : cameras) {
    const CameraIntrinsics& K =
        inputs && inputs->intrinsics.count(c.name) ? inputs->intrinsics.at(c.name) : c.intrinsics;
    b.lin[c.name] = K.linearArray();
    b.dist[c.name] = K.dist.asArray();
  }
  if (inputs) *b.scale = inputs->scale;
  std::map<std::string, int> per_cam;
  for (const auto& v : views) {
    if (!b.placements.count(v.placement) || v.circles.empty()) continue;
    double* bar5 = b.placements[v.placement].data();
    double* roll = &b.rolls[v.placement];
    double* cam6 = v.camera == base ? nullptr : b.cams[v.camera].data();
    const FixedIntrinsics K = FixedIntrinsics::of(*intr[v.camera]);
    for (const auto& p : v.circles) {
      CirclePoint cp = circlePoint(target.position(p.id), 0, target.diameter(p.id), p.centre_px);
      if (exact) {  // the model's own prediction
        cp.u = cp.v = 0;
        const Eigen::Vector2d pred = barResidual(model, cp, K, cam6, bar5, roll);
        cp.u = pred.x(), cp.v = pred.y();
      }
      double* lin = b.lin[v.camera].data();
      double* dist = b.dist[v.camera].data();
      b.image_residuals.push_back(
          cam6 ? b.problem->AddResidualBlock(barCost<BarCameraCost>(model, cp), loss, cam6, bar5,
                                             roll, lin, dist, b.scale.get())
               : b.problem->AddResidualBlock(barCost<BarBaseCost>(model, cp), loss, bar5, roll, lin,
                                             dist, b.scale.get()));
      ++b.observations;
      ++per_cam[v.camera];
    }
    b.views.push_back(&v);
  }
  if (!disc)  // the point model does not depend on the roll
    for (auto& [pl, r] : b.rolls)
      if (b.problem->HasParameterBlock(&r)) b.problem->SetParameterBlockConstant(&r);
  // The inputs held unless refined (addLinePriors).
  for (auto& [name, l] : b.lin)
    if (b.problem->HasParameterBlock(l.data())) {
      b.problem->SetParameterBlockConstant(l.data());
      b.problem->SetParameterBlockConstant(b.dist[name].data());
    }
  if (b.problem->HasParameterBlock(b.scale.get()))
    b.problem->SetParameterBlockConstant(b.scale.get());
  for (const auto& [name, pose] : b.cams)
    if (!per_cam.count(name))
      throw SolveError("method L: camera " + name +
                       " has no observation in a placement seen by two or more cameras");
  return b;
}

// The adjustment covariance (calib/optim/adjustment_covariance.hpp) with what to check when the
// data do not determine it.
template <class F>
AdjustmentCovariance withHint(F&& f) {
  try {
    return f();
  } catch (const SolveError& e) {
    throw SolveError(std::string(e.what()) +
                     "; check that each camera sees each of its placements with 3 or more points "
                     "and that the placements are not all parallel");
  }
}

std::vector<AdjustedPose> adjustedPoses(Built& b) {
  std::vector<AdjustedPose> out;
  for (auto& [name, p6] : b.cams) out.push_back({name, p6.data()});
  return out;
}

// Exact inputs: (JᵀJ)⁻¹ of the camera blocks, marginal over the placements, times `scale`
// (σ0², or σ² for the bound), into `out`: covariance, given the intrinsics (the same), the
// noise-only budget, the joint covariance.
void exactCovariance(Built& b, const std::string& who, double scale, LineBundleResult& out) {
  const AdjustmentCovariance a = withHint(
      [&] { return unweightedAdjustmentCovariance(*b.problem, adjustedPoses(b), scale, who); });
  out.joint_covariance = a.joint;
  for (const auto& c : a.cameras) {
    out.covariance[c.camera] = c.covariance;
    out.covariance_given_intrinsics[c.camera] = c.covariance_given_intrinsics;
    out.budget.push_back(c.budget);
  }
}

}  // namespace

std::vector<Eigen::Vector2d> lineViewResiduals(const BarTarget& target, const CameraIntrinsics& cam,
                                               const Pose& T_base_cam,
                                               const BarPlacement& placement,
                                               const TargetView& view, bool disc_centroid_model) {
  std::vector<Eigen::Vector2d> r;
  if (!disc_centroid_model) {
    const Pose T_cam_base = T_base_cam.inverse();
    for (const auto& p : view.circles)
      r.push_back(cam.project(T_cam_base * placement.point(target.position(p.id))) - p.centre_px);
    return r;
  }
  const Pose6 cam6 = pose6FromPose(T_base_cam);
  const std::array<double, 5> bar5 = toBar5(placement);
  const double roll = placement.roll;
  const FixedIntrinsics K = FixedIntrinsics::of(cam);
  for (const auto& p : view.circles)
    r.push_back(
        barResidual(BarModel::DiscFast,
                    circlePoint(target.position(p.id), 0, target.diameter(p.id), p.centre_px), K,
                    cam6.data(), bar5.data(), &roll));
  return r;
}

namespace {

// Ends the disc model's adjustment once the cameras' poses (and the refined inputs) have
// settled, instead of when the whole parameter vector has. Why: the display rolls are weakly
// determined (the bias moves by ~0.01 px per rad of roll) and Gauss-Newton converges on them
// only linearly (~0.75 per iteration, the neglected second-order term being comparable to
// JᵀJ along them): 85-90 iterations per 40-placement solve, the last ~half moving the
// extrinsics by < 1e-3″. Settled: two successive successful steps each moved every camera by
// < 1e-8 rad and < 1e-6 mm, every refined focal length / principal point by < 1e-6 px,
// distortion by < 1e-9 and the bar's scale by < 1e-11; at the observed rate the remaining way
// to the minimum is then ~3 steps: ~5e-3″ / 3e-6 mm, < 1e-3 of the extrinsics' 1σ
// (bench_line's A/B against the Jet path, run to the full tolerances, prints the difference).
// Only on the closed-form path (the Jet path stays the pre-issue-23 solve) and only when
// cameras are estimated.
class Settled : public ceres::IterationCallback {
 public:
  Settled(Built& b, const LineBundleOptions& o) {
    if (!o.disc_centroid_model || o.disc_jacobian != DiscJacobian::Analytic || o.fix_cameras)
      return;
    auto watch = [&](double* p, int n, double tol, bool rot3) {
      if (!b.problem->HasParameterBlock(p) || b.problem->IsParameterBlockConstant(p)) return;
      for (int i = 0; i < n; ++i)
        watched_.push_back({p + i, p[i], rot3 && (i % 6) < 3 ? kRotation : tol});
    };
    for (auto& [name, p6] : b.cams) watch(p6.data(), 6, kTranslation, true);
    for (auto& [name, l] : b.lin) watch(l.data(), 5, kLinear, false);
    for (auto& [name, d] : b.dist) watch(d.data(), 5, kDistortion, false);
    watch(b.scale.get(), 1, kScale, false);
  }
  bool active() const { return !watched_.empty(); }
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration == 0 || !s.step_is_successful) return ceres::SOLVER_CONTINUE;
    bool small = true;
    for (auto& w : watched_) {
      small = small && std::abs(*w.value - w.last) < w.tol;
      w.last = *w.value;
    }
    quiet_ = small ? quiet_ + 1 : 0;
    return quiet_ >= 2 ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  static constexpr double kRotation = 1e-8, kTranslation = 1e-6, kLinear = 1e-6, kDistortion = 1e-9,
                          kScale = 1e-11;
  struct Watched {
    const double* value;
    double last, tol;
  };
  std::vector<Watched> watched_;
  int quiet_ = 0;
};

// Solves a built problem and reads poses, placements, residuals and σ0 (no covariance).
LineBundleResult solveBuilt(Built& b, const std::vector<NamedCamera>& cameras,
                            const std::string& base, const LineBundleOptions& options,
                            const BarTarget& target) {
  if (options.fix_cameras)
    for (auto& [name, p6] : b.cams) b.problem->SetParameterBlockConstant(p6.data());
  // Dogleg (solver_options.hpp): with intrinsics under priors LM ended 162 of the 192 solves
  // of the 3-camera tolerance coverage test at its cap, most still ≥ 0.5σ short of the minimum
  // in the extrinsics (mean d² 7.7 for 6, docs/accuracy.md "Coverage tests").
  AdjustmentOptions ao = jointAdjustment(options.max_iterations);
  ao.trust_region = ceres::DOGLEG;
  ceres::Solver::Options so = ao.solverOptions();
  Settled settled(b, options);
  if (settled.active()) {
    so.callbacks.push_back(&settled);
    so.update_state_every_iteration = true;
  }
  ceres::Solver::Summary summary;
  ceres::Solve(so, b.problem.get(), &summary);
  if (!summary.IsSolutionUsable())
    throw SolveError("method L: bundle adjustment failed: " + summary.message);

  LineBundleResult out;
  out.T_base_cam[base] = Pose::Identity();
  for (const auto& [name, p6] : b.cams) out.T_base_cam[name] = poseFromPose6(p6);
  for (const auto& [pl, a] : b.placements)
    out.placements.push_back(fromBar5(pl, a, options.disc_centroid_model ? b.rolls.at(pl) : 0.0));
  out.observations = b.observations;
  out.parameters = (options.fix_cameras ? 0 : 6 * static_cast<int>(b.cams.size())) +
                   5 * static_cast<int>(b.placements.size()) +
                   (options.disc_centroid_model ? static_cast<int>(b.rolls.size()) : 0);
  // A roll prior is one more residual per roll: it cancels the roll's unknown in the count.
  out.dof =
      2 * out.observations - out.parameters +
      (options.disc_centroid_model && options.roll_prior_rad > 0 ? static_cast<int>(b.rolls.size())
                                                                 : 0);
  out.iterations = static_cast<int>(summary.iterations.size());
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  if (out.dof <= 0)
    throw SolveError("method L: " + std::to_string(2 * out.observations) + " residuals for " +
                     std::to_string(out.parameters) + " unknowns; add placements or points");
  std::map<std::string, const CameraIntrinsics*> intr;
  for (const auto& c : cameras) intr[c.name] = &c.intrinsics;
  double ssr = 0;
  for (const TargetView* v : b.views) {
    std::vector<Eigen::Vector2d> r;
    double* cam6 = v->camera == base ? nullptr : b.cams[v->camera].data();
    const FixedIntrinsics K = b.input_blocks
                                  ? FixedIntrinsics{b.lin.at(v->camera), b.dist.at(v->camera)}
                                  : FixedIntrinsics::of(*intr[v->camera]);
    const double sc = b.input_blocks ? *b.scale : 1.0;
    for (const auto& p : v->circles)
      r.push_back(barResidual(
          barModel(options.disc_centroid_model, options.disc_jacobian),
          circlePoint(sc * target.position(p.id), 0, sc * target.diameter(p.id), p.centre_px), K,
          cam6, b.placements[v->placement].data(), &b.rolls[v->placement]));
    ViewResidual vr{v->placement, v->camera, static_cast<int>(r.size()), 0, 0};
    for (const auto& e : r) {
      vr.rms_px += e.squaredNorm();
      vr.max_px = std::max(vr.max_px, e.norm());
    }
    ssr += vr.rms_px;
    vr.rms_px = std::sqrt(vr.rms_px / std::max<int>(1, vr.points));
    out.views.push_back(vr);
  }
  out.sigma0_px = std::sqrt(ssr / out.dof);
  for (const auto& c : cameras) out.refined.intrinsics[c.name] = c.intrinsics;
  return out;
}

AdjustmentPriors addLinePriors(Built& b, const std::vector<NamedCamera>& cameras,
                               const LineUncertainty& u, const LineBundleOptions& opt) {
  AdjustmentPriors book;
  for (const auto& c : cameras) {
    const auto it = u.intrinsics.find(c.name);
    if (it == u.intrinsics.end() || !(it->second.diagonal().maxCoeff() > 0)) continue;
    double* lin = b.lin.at(c.name).data();
    if (!b.problem->HasParameterBlock(lin)) continue;
    addIntrinsicsPrior(*b.problem, lin, b.dist.at(c.name).data(), c.intrinsics, it->second,
                       opt.refine_intrinsics, book);
  }
  if (u.spacing_scale_sigma > 0 && b.problem->HasParameterBlock(b.scale.get()))
    addScalarPrior(*b.problem, b.scale.get(), 1.0, u.spacing_scale_sigma, opt.refine_spacing,
                   InputSource::Target, book);
  return book;
}

// Covariance of the weighted problem (image residuals already scaled by 1/σ_d², priors
// whitened), marginal over every refined input plus the held inputs' consider terms, and the
// error budget by source.
void weightedCovariance(Built& b, const AdjustmentPriors& book, LineBundleResult& out) {
  AdjustedInputs inputs;
  for (auto& [name, l] : b.lin)
    if (b.problem->HasParameterBlock(l.data()))
      inputs.intrinsics.push_back({name, l.data(), b.dist.at(name).data()});
  inputs.scale = b.scale.get();
  const AdjustmentCovariance a = withHint([&] {
    return weightedAdjustmentCovariance(*b.problem, adjustedPoses(b), inputs, b.image_residuals,
                                        book, "method L bundle adjustment");
  });
  out.joint_covariance = a.joint;
  for (const auto& c : a.cameras) {
    out.covariance[c.camera] = c.covariance;
    out.covariance_given_intrinsics[c.camera] = c.covariance_given_intrinsics;
    out.budget.push_back(c.budget);
  }
  for (size_t k = 0; k < inputs.intrinsics.size(); ++k)
    out.refined.intrinsics_covariance[inputs.intrinsics[k].camera] = a.intrinsics[k];
}

// The refined inputs of a pass with input blocks, and their shifts in prior σ.
void readRefined(const Built& b, const std::vector<NamedCamera>& cameras, const LineUncertainty& u,
                 LineRefinedInputs& r) {
  for (const auto& c : cameras) {
    const double* l = b.lin.at(c.name).data();
    const double* d = b.dist.at(c.name).data();
    r.intrinsics[c.name] = adjustedIntrinsics(c.intrinsics, l, d);
    const auto it = u.intrinsics.find(c.name);
    r.intrinsics_shift_sigma[c.name] = it != u.intrinsics.end()
                                           ? intrinsicsShiftSigma(c.intrinsics, l, d, it->second)
                                           : std::array<double, 10>{};
    r.intrinsics_refined[c.name] =
        it != u.intrinsics.end() && it->second.diagonal().maxCoeff() > 0 &&
        b.problem->HasParameterBlock(l) && !b.problem->IsParameterBlockConstant(l);
  }
  r.spacing_scale = *b.scale;
  r.spacing_shift_sigma = u.spacing_scale_sigma > 0 ? (*b.scale - 1) / u.spacing_scale_sigma : 0;
}

}  // namespace

LineBundleResult adjustLine(const BarTarget& target, const std::vector<NamedCamera>& cameras,
                            const std::string& base, const std::vector<TargetView>& views,
                            const std::map<std::string, Pose>& initial_T_base_cam,
                            const std::vector<BarPlacement>& initial_placements,
                            const LineBundleOptions& options, const LineUncertainty& u) {
  if (!u.any() || options.fix_cameras) {
    Built b =
        build(target, cameras, base, views, initial_T_base_cam, initial_placements,
              options.huber_px, false, barModel(options.disc_centroid_model, options.disc_jacobian),
              options.roll_prior_rad);
    LineBundleResult out = solveBuilt(b, cameras, base, options, target);
    if (options.covariance && !options.fix_cameras && !b.cams.empty())
      exactCovariance(b, "method L bundle adjustment", out.sigma0_px * out.sigma0_px, out);
    return out;
  }
  // The given inputs held first: the residual scale to weigh the priors against, and a start.
  LineBundleOptions held = options;
  held.covariance = false;
  const LineBundleResult first =
      adjustLine(target, cameras, base, views, initial_T_base_cam, initial_placements, held);
  InputStart st;
  for (const auto& c : cameras) st.intrinsics[c.name] = c.intrinsics;
  std::map<std::string, Pose> T = first.T_base_cam;
  std::vector<BarPlacement> P = first.placements;
  std::unique_ptr<Built> b;
  AdjustmentPriors book;
  LineBundleResult out;
  const WeightedPassesResult passes = runWeightedPasses(first.sigma0_px, [&](double sigma) {
    st.sigma_px = sigma;
    b = std::make_unique<Built>(build(target, cameras, base, views, T, P, options.huber_px, false,
                                      barModel(options.disc_centroid_model, options.disc_jacobian),
                                      options.roll_prior_rad, &st));
    book = addLinePriors(*b, cameras, u, options);
    out = solveBuilt(*b, cameras, base, options, target);
    readRefined(*b, cameras, u, out.refined);
    st.intrinsics = out.refined.intrinsics;
    st.scale = out.refined.spacing_scale;
    T = out.T_base_cam;
    P = out.placements;
    return out.sigma0_px;
  });
  out.refined.passes = passes.passes;
  out.refined.residual_sigma_px = passes.sigma_px;
  if (options.covariance && !b->cams.empty()) weightedCovariance(*b, book, out);
  return out;
}

std::map<std::string, Eigen::Matrix<double, 6, 6>> lineCramerRao(
    const BarTarget& target, const std::vector<NamedCamera>& cameras, const std::string& base,
    const std::vector<TargetView>& views, const std::map<std::string, Pose>& T_base_cam,
    const std::vector<BarPlacement>& placements, double sigma_px, bool disc_centroid_model,
    const LineUncertainty& u, const LineBundleOptions& options) {
  if (u.any()) {
    InputStart st;
    st.sigma_px = sigma_px;
    Built b = build(target, cameras, base, views, T_base_cam, placements, 0, true,
                    barModel(disc_centroid_model, options.disc_jacobian), 0.0, &st);
    const AdjustmentPriors book = addLinePriors(b, cameras, u, options);
    LineBundleResult r;
    weightedCovariance(b, book, r);
    return r.covariance;
  }
  Built b = build(target, cameras, base, views, T_base_cam, placements, 0, true,
                  barModel(disc_centroid_model, options.disc_jacobian),
                  disc_centroid_model ? LineBundleOptions{}.roll_prior_rad : 0.0);
  LineBundleResult r;
  exactCovariance(b, "method L Cramer-Rao bound", sigma_px * sigma_px, r);
  return r.covariance;
}

}  // namespace spancal
