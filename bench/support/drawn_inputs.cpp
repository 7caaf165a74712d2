#include "bench/support/drawn_inputs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

namespace spancal::study {

IntrinsicsCovariance diagonalCovariance(const IntrinsicsSigma& sigma) {
  IntrinsicsCovariance C = IntrinsicsCovariance::Zero();
  for (int i = 0; i < 10; ++i)
    C(i, i) = sigma[static_cast<size_t>(i)] * sigma[static_cast<size_t>(i)];
  return C;
}

void drawIntrinsics(CameraIntrinsics& K, const IntrinsicsSigma& sigma, std::mt19937_64& rng,
                    std::normal_distribution<double>& normal) {
  double* const p[10] = {&K.fx,      &K.fy,      &K.cx,      &K.cy,      &K.skew,
                         &K.dist.k1, &K.dist.k2, &K.dist.p1, &K.dist.p2, &K.dist.k3};
  for (size_t i = 0; i < sigma.size(); ++i)
    if (sigma[i] > 0) *p[i] += sigma[i] * normal(rng);
}

void PoseErrorAcc::add(const Pose& truth, const Pose& est, const Matrix6d& C) {
  const PoseDifference d = poseDifference(truth, est);
  rot2 += d.rotation_arcsec * d.rotation_arcsec;
  tr2 += d.translation_mm * d.translation_mm;
  addPredicted(C);
}

void PoseErrorAcc::addPredicted(const Matrix6d& C) {
  prot2 += C.topLeftCorner<3, 3>().trace() * kRadToArcsec * kRadToArcsec;
  ptr2 += C.bottomRightCorner<3, 3>().trace();
  ++n;
}

double PoseErrorAcc::rot() const { return std::sqrt(rot2 / n); }
double PoseErrorAcc::tr() const { return std::sqrt(tr2 / n); }
double PoseErrorAcc::prot() const { return std::sqrt(prot2 / n); }
double PoseErrorAcc::ptr() const { return std::sqrt(ptr2 / n); }

void printPoseErrorTable(const std::map<std::string, PoseErrorAcc>& acc) {
  std::printf(
      "| configuration | sessions | rotation error RMS (arcsec) | predicted 1σ | ratio | "
      "translation error RMS (mm) | predicted 1σ | ratio | gate refusals "
      "|\n|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& [k, a] : acc) {
    if (k.find("CRB") != std::string::npos) {
      std::printf("| %s | %d | | %.3f | | | %.4f | | |\n", k.c_str(), a.n, a.prot(), a.ptr());
      continue;
    }
    std::printf("| %s | %d | %.3f | %.3f | %.2f | %.4f | %.4f | %.2f | %d |\n", k.c_str(), a.n,
                a.rot(), a.prot(), a.rot() / a.prot(), a.tr(), a.ptr(), a.tr() / a.ptr(),
                a.refused);
  }
}

void DetectionErrorSums::add(const Detected& d) {
  for (size_t i = 0; i < d.views.size(); ++i)
    for (size_t k = 0; k < d.views[i].circles.size(); ++k) {
      const CircleObservation& c = d.views[i].circles[k];
      error_ss += (c.centre_px - d.truth[i][k]).squaredNorm();
      predicted_ss += 2 * std::pow(c.sigma_px, 2);
      n += 2;
    }
}

double DetectionErrorSums::errorRms() const {
  return std::sqrt(error_ss / static_cast<double>(std::max(1L, n)));
}

void DetectionErrorSums::add(const DetectionErrorSums& o) {
  error_ss += o.error_ss;
  predicted_ss += o.predicted_ss;
  n += o.n;
}

double DetectionErrorSums::predictedRms() const {
  return std::sqrt(predicted_ss / static_cast<double>(std::max(1L, n)));
}

CommandLine& addSessionRunOptions(CommandLine& cl, SessionRunOptions& o) {
  return cl.option("--cache", o.cache)
      .option("--first", o.first)
      .flag("--render-only", o.render_only)
      .flag("--diag", o.diag);
}

std::string SessionCache::path(int session) const {
  return dir_ + "/session_" + std::to_string(session) + ".txt";
}

bool SessionCache::read(int session, Detected& d) const {
  if (dir_.empty()) return false;
  std::ifstream f(path(session));
  if (!f) return false;
  size_t nv = 0;
  std::string tag;
  if (!(f >> tag >> nv) || tag != "views") return false;
  for (size_t i = 0; i < nv; ++i) {
    TargetView v;
    size_t nc = 0;
    if (!(f >> tag >> v.placement) || tag != "view") return false;
    if (with_group_ && !(f >> v.group)) return false;
    if (!(f >> v.camera >> nc)) return false;
    std::vector<Eigen::Vector2d> t;
    for (size_t k = 0; k < nc; ++k) {
      CircleObservation o;
      Eigen::Vector2d x;
      if (!(f >> o.id >> o.centre_px.x() >> o.centre_px.y() >> o.sigma_px >> o.area_px >> x.x() >>
            x.y()))
        return false;
      v.circles.push_back(o);
      t.push_back(x);
    }
    d.views.push_back(v);
    d.truth.push_back(t);
  }
  return true;
}

void SessionCache::write(int session, const Detected& d) const {
  if (dir_.empty()) return;
  const std::string p = path(session);
  std::ofstream f(p + ".tmp");
  f.precision(17);
  f << "views " << d.views.size() << "\n";
  for (size_t i = 0; i < d.views.size(); ++i) {
    const TargetView& v = d.views[i];
    f << "view " << v.placement << " ";
    if (with_group_) f << v.group << " ";
    f << v.camera << " " << v.circles.size() << "\n";
    for (size_t k = 0; k < v.circles.size(); ++k) {
      const CircleObservation& o = v.circles[k];
      f << o.id << " " << o.centre_px.x() << " " << o.centre_px.y() << " " << o.sigma_px << " "
        << o.area_px << " " << d.truth[i][k].x() << " " << d.truth[i][k].y() << "\n";
    }
  }
  f.close();
  std::rename((p + ".tmp").c_str(), p.c_str());
}

}  // namespace spancal::study
