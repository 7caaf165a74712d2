#include "calib/line/line_bundle.hpp"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>

#include <cmath>
#include <memory>
#include <set>

#include "calib/core/error.hpp"
#include "calib/geometry/disc_projection.hpp"
#include "calib/optim/covariance.hpp"
#include "calib/optim/pose_math.hpp"

namespace spancal {

namespace {

// bar5 = [P_f (3), alpha, beta]: eq. (7).
template <typename T>
void barPoint(const T* bar5, double s, T* P) {
  const T cb = cos(bar5[4]);
  P[0] = bar5[0] + s * cb * sin(bar5[3]);
  P[1] = bar5[1] + s * cb * cos(bar5[3]);
  P[2] = bar5[2] + s * sin(bar5[4]);
}

struct Observed {
  std::array<double, 5> lin{}, dist{};
  double s = 0;         // position along the bar, mm
  double u = 0, v = 0;  // measured centre, px

  template <typename T>
  bool residual(const T* p_cam, T* r) const {
    T l[5], d[5], px[2];
    for (size_t i = 0; i < 5; ++i) l[i] = T(lin[i]), d[i] = T(dist[i]);
    projectToPixel(l, d, p_cam, px);
    r[0] = px[0] - u;
    r[1] = px[1] - v;
    return true;
  }
};

// Base camera: p_cam = P (eq. 8, first line).
struct LineBaseCost {
  Observed o;
  template <typename T>
  bool operator()(const T* bar5, T* r) const {
    T P[3];
    barPoint(bar5, o.s, P);
    return o.residual(P, r);
  }
};

// Other camera: p_cam = R_base_cam^T (P - t_base_cam) (eq. 8, second line).
struct LineCameraCost {
  Observed o;
  template <typename T>
  bool operator()(const T* base_cam6, const T* bar5, T* r) const {
    T R[9], t[3], P[3];
    pose6ToRt(base_cam6, R, t);
    barPoint(bar5, o.s, P);
    const T q[3] = {P[0] - t[0], P[1] - t[1], P[2] - t[2]};
    T pc[3];
    for (int i = 0; i < 3; ++i) pc[i] = R[i] * q[0] + R[3 + i] * q[1] + R[6 + i] * q[2];
    return o.residual(pc, r);
  }
};

// The display frame of a placement, row-major: columns d (the bar), n x d, n (plane normal,
// BarPlacement::planeNormal()).
template <typename T>
void barFrame(const T* bar5, const T* roll, T* R) {
  const T cb = cos(bar5[4]);
  const T d[3] = {cb * sin(bar5[3]), cb * cos(bar5[3]), sin(bar5[4])};
  T n0[3] = {d[2] * d[0], d[2] * d[1], T(-1) + d[2] * d[2]};
  const T len = sqrt(n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2]);
  for (auto& v : n0) v /= len;
  const T e[3] = {d[1] * n0[2] - d[2] * n0[1], d[2] * n0[0] - d[0] * n0[2],
                  d[0] * n0[1] - d[1] * n0[0]};
  const T c = cos(roll[0]), s = sin(roll[0]);
  const T n[3] = {c * n0[0] + s * e[0], c * n0[1] + s * e[1], c * n0[2] + s * e[2]};
  const T y[3] = {n[1] * d[2] - n[2] * d[1], n[2] * d[0] - n[0] * d[2], n[0] * d[1] - n[1] * d[0]};
  for (int i = 0; i < 3; ++i) R[3 * i] = d[i], R[3 * i + 1] = y[i], R[3 * i + 2] = n[i];
}

// Area-centroid model (calib/geometry/disc_projection.hpp) of one bar circle.
struct DiscObserved {
  Observed o;
  double diameter = 0;
  template <typename T>
  bool residual(const T* R, const T* t, T* r) const {
    T l[5], d[5], px[2];
    for (size_t i = 0; i < 5; ++i) l[i] = T(o.lin[i]), d[i] = T(o.dist[i]);
    discImageCentroid(l, d, R, t, T(o.s), T(0), T(diameter), px);
    r[0] = px[0] - o.u;
    r[1] = px[1] - o.v;
    return true;
  }
};

struct LineDiscBaseCost {
  DiscObserved m;
  template <typename T>
  bool operator()(const T* bar5, const T* roll, T* r) const {
    T R[9];
    barFrame(bar5, roll, R);
    return m.residual(R, bar5, r);  // t = P_f
  }
};

struct LineDiscCameraCost {
  DiscObserved m;
  template <typename T>
  bool operator()(const T* base_cam6, const T* bar5, const T* roll, T* r) const {
    T Rbc[9], tbc[3], Rbt[9], R[9], t[3];
    pose6ToRt(base_cam6, Rbc, tbc);
    barFrame(bar5, roll, Rbt);
    mulTransposeA(Rbc, Rbt, R);
    const T q[3] = {bar5[0] - tbc[0], bar5[1] - tbc[1], bar5[2] - tbc[2]};
    for (int i = 0; i < 3; ++i) t[i] = Rbc[i] * q[0] + Rbc[3 + i] * q[1] + Rbc[6 + i] * q[2];
    return m.residual(R, t, r);
  }
};

// Prior on a display roll: (roll - roll0) / sigma, a residual next to pixel residuals, so sigma
// is in rad per px of residual. Off by default (line_bundle.hpp says why).
struct RollPrior {
  double roll0 = 0, sigma = 1;
  template <typename T>
  bool operator()(const T* roll, T* r) const {
    r[0] = (roll[0] - T(roll0)) / T(sigma);
    return true;
  }
};

struct Built {
  std::unique_ptr<ceres::Problem> problem;
  std::map<std::string, Pose6> cams;                // non-base
  std::map<int, std::array<double, 5>> placements;  // used ones
  std::map<int, double> rolls;                      // with the disc-centroid model
  std::vector<const BarView*> views;                // used ones
  int observations = 0;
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
Built build(const BarTarget& target, const std::vector<LineCamera>& cameras,
            const std::string& base, const std::vector<BarView>& views,
            const std::map<std::string, Pose>& T_base_cam,
            const std::vector<BarPlacement>& placements, double huber_px, bool exact, bool disc,
            double roll_prior_rad) {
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
    if (!v.points.empty()) seen[v.placement].insert(v.camera);
  }
  Built b;
  b.problem = std::make_unique<ceres::Problem>();
  std::map<int, const BarPlacement*> init;
  for (const auto& p : placements) init[p.placement] = &p;
  for (const auto& [pl, cams] : seen)
    if (cams.size() >= 2) {
      if (!init.count(pl))
        throw InputError("method L: no initial value for placement " + std::to_string(pl));
      b.placements[pl] = toBar5(*init[pl]);
      if (disc) {
        b.rolls[pl] = init[pl]->roll;
        if (roll_prior_rad > 0)
          b.problem->AddResidualBlock(new ceres::AutoDiffCostFunction<RollPrior, 1, 1>(
                                          new RollPrior{init[pl]->roll, roll_prior_rad}),
                                      nullptr, &b.rolls[pl]);
      }
    }
  for (const auto& c : cameras)
    if (c.name != base) {
      const auto it = T_base_cam.find(c.name);
      if (it == T_base_cam.end())
        throw SolveError("method L: camera " + c.name +
                         " shares no two placements with the cameras already placed");
      b.cams[c.name] = pose6FromPose(it->second);
    }
  ceres::LossFunction* loss = huber_px > 0 ? new ceres::HuberLoss(huber_px) : nullptr;
  std::map<std::string, int> per_cam;
  for (const auto& v : views) {
    if (!b.placements.count(v.placement) || v.points.empty()) continue;
    double* bar5 = b.placements[v.placement].data();
    const CameraIntrinsics& K = *intr[v.camera];
    const Pose T = v.camera == base ? Pose::Identity() : poseFromPose6(b.cams[v.camera]);
    const BarPlacement bp = fromBar5(v.placement, b.placements[v.placement]);
    for (const auto& p : v.points) {
      Observed o{K.linearArray(), K.dist.asArray(), target.position(p.id), p.px.x(), p.px.y()};
      if (exact) {
        const Eigen::Vector2d pred = K.project(T.inverse() * bp.point(o.s));
        o.u = pred.x(), o.v = pred.y();
      }
      if (disc) {
        double* roll = &b.rolls[v.placement];
        DiscObserved m{o, target.diameter(p.id)};
        if (exact) {  // the model's own prediction
          m.o.u = m.o.v = 0;
          double r[2];
          if (v.camera == base)
            LineDiscBaseCost{m}(bar5, roll, r);
          else
            LineDiscCameraCost{m}(b.cams[v.camera].data(), bar5, roll, r);
          m.o.u = r[0], m.o.v = r[1];
        }
        if (v.camera == base)
          b.problem->AddResidualBlock(
              new ceres::AutoDiffCostFunction<LineDiscBaseCost, 2, 5, 1>(new LineDiscBaseCost{m}),
              loss, bar5, roll);
        else
          b.problem->AddResidualBlock(
              new ceres::AutoDiffCostFunction<LineDiscCameraCost, 2, 6, 5, 1>(
                  new LineDiscCameraCost{m}),
              loss, b.cams[v.camera].data(), bar5, roll);
      } else if (v.camera == base)
        b.problem->AddResidualBlock(
            new ceres::AutoDiffCostFunction<LineBaseCost, 2, 5>(new LineBaseCost{o}), loss, bar5);
      else
        b.problem->AddResidualBlock(
            new ceres::AutoDiffCostFunction<LineCameraCost, 2, 6, 5>(new LineCameraCost{o}), loss,
            b.cams[v.camera].data(), bar5);
      ++b.observations;
      ++per_cam[v.camera];
    }
    b.views.push_back(&v);
  }
  for (const auto& [name, pose] : b.cams)
    if (!per_cam.count(name))
      throw SolveError("method L: camera " + name +
                       " has no observation in a placement seen by two or more cameras");
  return b;
}

// (J^T J)^-1 of the camera blocks, from the dense normal matrix of all blocks (cameras first):
// a few hundred unknowns, so a dense Cholesky is ~1 ms where ceres::Covariance's SVD is ~80.
// Converted to the perturbation convention of extrinsics.hpp (calib/optim).
std::map<std::string, Eigen::Matrix<double, 6, 6>> cameraCovariances(Built& b,
                                                                     const std::string& who) {
  ceres::Problem::EvaluateOptions eo;
  for (auto& [name, p6] : b.cams) eo.parameter_blocks.push_back(p6.data());
  for (auto& [pl, a] : b.placements) eo.parameter_blocks.push_back(a.data());
  for (auto& [pl, r] : b.rolls) eo.parameter_blocks.push_back(&r);
  eo.apply_loss_function = true;
  ceres::CRSMatrix J;
  b.problem->Evaluate(eo, nullptr, nullptr, nullptr, &J);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(J.num_cols, J.num_cols);
  for (int r = 0; r < J.num_rows; ++r)
    for (int i = J.rows[static_cast<size_t>(r)]; i < J.rows[static_cast<size_t>(r) + 1]; ++i)
      for (int k = J.rows[static_cast<size_t>(r)]; k < J.rows[static_cast<size_t>(r) + 1]; ++k)
        H(J.cols[static_cast<size_t>(i)], J.cols[static_cast<size_t>(k)]) +=
            J.values[static_cast<size_t>(i)] * J.values[static_cast<size_t>(k)];
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(H);
  const double dmax = ldlt.vectorD().cwiseAbs().maxCoeff();
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-14 * dmax))
    throw SolveError(who +
                     ": the observations do not determine every unknown (singular normal "
                     "matrix); check that each camera sees each of its placements with 3 or "
                     "more points and that the placements are not all parallel");
  const int nc = 6 * static_cast<int>(b.cams.size());
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(J.num_cols, nc);
  E.topRows(nc).setIdentity();
  const Eigen::MatrixXd C = ldlt.solve(E).topRows(nc);
  std::map<std::string, Eigen::Matrix<double, 6, 6>> out;
  int i = 0;
  for (const auto& [name, p6] : b.cams) {
    out[name] = pose6CovarianceToPerturbation(p6, C.block<6, 6>(6 * i, 6 * i));
    ++i;
  }
  return out;
}

}  // namespace

std::vector<Eigen::Vector2d> lineViewResiduals(const BarTarget& target, const CameraIntrinsics& cam,
                                               const Pose& T_base_cam,
                                               const BarPlacement& placement, const BarView& view,
                                               bool disc_centroid_model) {
  std::vector<Eigen::Vector2d> r;
  if (!disc_centroid_model) {
    const Pose T_cam_base = T_base_cam.inverse();
    for (const auto& p : view.points)
      r.push_back(cam.project(T_cam_base * placement.point(target.position(p.id))) - p.px);
    return r;
  }
  const Pose6 cam6 = pose6FromPose(T_base_cam);
  const std::array<double, 5> bar5 = toBar5(placement);
  const double roll = placement.roll;
  for (const auto& p : view.points) {
    const DiscObserved m{
        {cam.linearArray(), cam.dist.asArray(), target.position(p.id), p.px.x(), p.px.y()},
        target.diameter(p.id)};
    Eigen::Vector2d e;
    LineDiscCameraCost{m}(cam6.data(), bar5.data(), &roll, e.data());
    r.push_back(e);
  }
  return r;
}

LineBundleResult adjustLine(const BarTarget& target, const std::vector<LineCamera>& cameras,
                            const std::string& base, const std::vector<BarView>& views,
                            const std::map<std::string, Pose>& initial_T_base_cam,
                            const std::vector<BarPlacement>& initial_placements,
                            const LineBundleOptions& options) {
  Built b = build(target, cameras, base, views, initial_T_base_cam, initial_placements,
                  options.huber_px, false, options.disc_centroid_model, options.roll_prior_rad);
  if (options.fix_cameras)
    for (auto& [name, p6] : b.cams) b.problem->SetParameterBlockConstant(p6.data());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = options.max_iterations;
  so.num_threads = 1;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.gradient_tolerance = 1e-14;
  ceres::Solver::Summary summary;
  ceres::Solve(so, b.problem.get(), &summary);
  if (!summary.IsSolutionUsable())
    throw SolveError("method L: bundle adjustment failed: " + summary.message);

  LineBundleResult out;
  out.T_base_cam[base] = Pose::Identity();
  for (const auto& [name, p6] : b.cams) out.T_base_cam[name] = poseFromPose6(p6);
  for (const auto& [pl, a] : b.placements)
    out.placements.push_back(fromBar5(pl, a, b.rolls.count(pl) ? b.rolls.at(pl) : 0.0));
  out.observations = b.observations;
  out.parameters = (options.fix_cameras ? 0 : 6 * static_cast<int>(b.cams.size())) +
                   5 * static_cast<int>(b.placements.size()) + static_cast<int>(b.rolls.size());
  // A roll prior is one more residual per roll: it cancels the roll's unknown in the count.
  out.dof = 2 * out.observations - out.parameters +
            (options.roll_prior_rad > 0 ? static_cast<int>(b.rolls.size()) : 0);
  out.iterations = static_cast<int>(summary.iterations.size());
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  if (out.dof <= 0)
    throw SolveError("method L: " + std::to_string(2 * out.observations) + " residuals for " +
                     std::to_string(out.parameters) + " unknowns; add placements or points");
  std::map<std::string, const CameraIntrinsics*> intr;
  for (const auto& c : cameras) intr[c.name] = &c.intrinsics;
  double ssr = 0;
  for (const BarView* v : b.views) {
    std::vector<Eigen::Vector2d> r;
    if (options.disc_centroid_model) {
      double* cam6 = v->camera == base ? nullptr : b.cams[v->camera].data();
      for (const auto& p : v->points) {
        const CameraIntrinsics& K = *intr[v->camera];
        const DiscObserved m{
            {K.linearArray(), K.dist.asArray(), target.position(p.id), p.px.x(), p.px.y()},
            target.diameter(p.id)};
        Eigen::Vector2d e;
        if (cam6)
          LineDiscCameraCost{m}(cam6, b.placements[v->placement].data(), &b.rolls[v->placement],
                                e.data());
        else
          LineDiscBaseCost{m}(b.placements[v->placement].data(), &b.rolls[v->placement], e.data());
        r.push_back(e);
      }
    } else {
      r = lineViewResiduals(target, *intr[v->camera], out.T_base_cam[v->camera],
                            fromBar5(v->placement, b.placements[v->placement]), *v, false);
    }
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
  if (options.covariance && !options.fix_cameras && !b.cams.empty()) {
    for (const auto& [name, C] : cameraCovariances(b, "method L bundle adjustment"))
      out.covariance[name] = C * (out.sigma0_px * out.sigma0_px);
  }
  return out;
}

std::map<std::string, Eigen::Matrix<double, 6, 6>> lineCramerRao(
    const BarTarget& target, const std::vector<LineCamera>& cameras, const std::string& base,
    const std::vector<BarView>& views, const std::map<std::string, Pose>& T_base_cam,
    const std::vector<BarPlacement>& placements, double sigma_px, bool disc_centroid_model) {
  Built b =
      build(target, cameras, base, views, T_base_cam, placements, 0, true, disc_centroid_model,
            disc_centroid_model ? LineBundleOptions{}.roll_prior_rad : 0.0);
  auto out = cameraCovariances(b, "method L Cramer-Rao bound");
  for (auto& [name, C] : out) C *= sigma_px * sigma_px;
  return out;
}

}  // namespace spancal
