// Accuracy study of method R on rendered images: the whole chain (renderer → detector →
// closed form → joint adjustment) against the rig the images were rendered from, next to the
// Cramér–Rao bound at the detection noise measured in the same images.
//
//   study_rod_rendered [trials=20] [noise_grey=2.0] [blur_px=0.8]
//
// Prints Markdown tables for docs/accuracy.md.
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include "calib/detect/circle_grid_detector.hpp"
#include "calib/render/render.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/rod/rod_solver.hpp"

#include "bench/support/command_line.hpp"
#include "bench/support/rod_views.hpp"

using namespace spancal;
using namespace spancal::study;

namespace {

struct Stats {
  std::vector<double> v;
  void add(double x) { v.push_back(x); }
  double rms() const {
    double s = 0;
    for (double x : v) s += x * x;
    return v.empty() ? 0 : std::sqrt(s / static_cast<double>(v.size()));
  }
  double mean() const {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0 : s / static_cast<double>(v.size());
  }
};

// Error of camera 2 (index 1) in base-frame components: rotation (rad) and translation (mm).
Eigen::Matrix<double, 6, 1> errorVector(const Pose& truth, const Pose& est) {
  const Eigen::AngleAxisd aa(est.rotation() * truth.rotation().transpose());
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = aa.axis() * aa.angle();
  e.tail<3>() = est.translation() - truth.translation();
  return e;
}

struct Config {
  const char* name;
  CentreModel model;
};

}  // namespace

int main(int argc, char** argv) {
  int trials = 20;
  double noise_grey = 2.0, blur_px = 0.8;
  if (!CommandLine()
           .positional("trials", trials)
           .positional("noise_grey", noise_grey)
           .positional("blur_px", blur_px)
           .parse(argc, argv))
    return 2;
  std::printf(
      "# method R on rendered images: %d trials, noise %.2f grey levels (8-bit), blur %.2f px\n\n",
      trials, noise_grey, blur_px);

  for (int placements : {1, 5}) {
    Stats det_err,
        det_bias;  // px per axis: detected vs true centroid; projected centre vs centroid
    std::map<std::string, std::vector<Eigen::Matrix<double, 6, 1>>> errors;
    std::map<std::string, Stats> rot_err, t_err;
    Stats pred_rot, pred_t, crb_rot, crb_t;
    Eigen::Matrix<double, 6, 6> crb_sum = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 6> pred_sum = Eigen::Matrix<double, 6, 6>::Zero();
    int refused = 0;
    for (int trial = 0; trial < trials; ++trial) {
      RodSimOptions o;
      o.cameras = 2;
      o.placements = placements;
      o.seed = 1000 + static_cast<uint64_t>(trial);
      RodSimulation sim = simulateRodRig(o);
      const CircleGridTarget target(sim.input.target);
      const PlanarScene scene = sceneFromCircleGrid(target);
      std::vector<TargetView> views;
      RenderOptions ro;
      ro.noise_sigma = noise_grey;
      ro.blur_sigma_px = blur_px;
      ro.supersample = 16;
      for (const TargetView& v : sim.input.views) {
        const RodView where = rodView(sim, v);
        const auto& intr = sim.input.cameras[where.camera].intrinsics;
        const Pose& T = where.T_cam_target;
        const CircleGridDetection d =
            renderAndDetectRodView(sim, target, scene, v, where, o.seed, ro);
        if (!d.found()) {
          ++refused;
          continue;
        }
        TargetView rv = v;
        rv.group = where.group;
        for (const auto& c : d.circles) {
          rv.circles.push_back({c.id, c.centre_px});
          const Eigen::Vector2d truth = trueCentroid(intr, T, target.circle(c.id));
          det_err.add(c.centre_px.x() - truth.x());
          det_err.add(c.centre_px.y() - truth.y());
          const Eigen::Vector2d proj = intr.project(T * target.circle(c.id).centre_target);
          det_bias.add((proj - truth).norm());
        }
        views.push_back(rv);
      }
      sim.input.views = views;
      const Config configs[] = {{"area centroid (ours)", CentreModel::AreaCentroid},
                                {"projected centre (papers')", CentreModel::ProjectedCentre}};
      for (const auto& cfg : configs) {
        RodSolveOptions so;
        so.centre_model = cfg.model;
        const RodSolution closed = solveRodClosedForm(sim.input, so);
        const RodSolution joint = refineRodJoint(sim.input, closed, so);
        for (const auto& [stage, sol] :
             {std::pair<const char*, const RodSolution*>{"closed form", &closed},
              {"joint", &joint}}) {
          const std::string key = std::string(cfg.name) + ", " + stage;
          const auto e = errorVector(sim.truth.T_base_cam[1], sol->parameters.T_base_cam[1]);
          errors[key].push_back(e);
          rot_err[key].add(e.head<3>().norm() * kRadToArcsec);
          t_err[key].add(e.tail<3>().norm());
        }
        if (cfg.model == CentreModel::AreaCentroid) {
          const auto& c = joint.extrinsics.cameras[1];
          pred_sum += c.covariance;
          pred_rot.add(std::sqrt(c.covariance.topLeftCorner<3, 3>().trace()) * kRadToArcsec);
          pred_t.add(std::sqrt(c.covariance.bottomRightCorner<3, 3>().trace()));
        }
      }
      // Cramér–Rao bound at the truth with the noise measured on this trial's detections.
      const double sigma_det = det_err.rms();
      const auto crb = rodCramerRaoBound(sim.input, sim.truth, sigma_det)[1];
      crb_sum += crb;
      crb_rot.add(std::sqrt(crb.topLeftCorner<3, 3>().trace()) * kRadToArcsec);
      crb_t.add(std::sqrt(crb.bottomRightCorner<3, 3>().trace()));
    }
    std::printf("## %d placement%s (%d trials, %d views refused)\n\n", placements,
                placements > 1 ? "s" : "", trials, refused);
    std::printf(
        "detection: error vs true area centroid %.4f px RMS per axis (%zu coordinates); "
        "perspective bias (projected centre vs area centroid) %.3f px RMS\n\n",
        det_err.rms(), det_err.v.size(), det_bias.rms());
    std::printf(
        "| solution | rotation error RMS (arcsec) | translation error RMS (mm) | / CRB (t) |\n");
    std::printf("|---|---|---|---|\n");
    for (const auto& [key, s] : t_err)
      std::printf("| %s | %.3f | %.4f | %.2f |\n", key.c_str(), rot_err[key].rms(), s.rms(),
                  s.rms() / crb_t.rms());
    std::printf("| Cramér–Rao bound at measured noise | %.3f | %.4f | 1.00 |\n", crb_rot.rms(),
                crb_t.rms());
    std::printf("| predicted 1σ of the joint fit (RMS over trials) | %.3f | %.4f | %.2f |\n\n",
                pred_rot.rms(), pred_t.rms(), pred_t.rms() / crb_t.rms());
    // Observed scatter of the joint fit about its own mean vs the predicted covariance.
    const auto& ej = errors["area centroid (ours), joint"];
    Eigen::Matrix<double, 6, 1> mean = Eigen::Matrix<double, 6, 1>::Zero();
    for (const auto& e : ej) mean += e;
    mean /= static_cast<double>(ej.size());
    double scatter_t = 0;
    for (const auto& e : ej) scatter_t += (e - mean).tail<3>().squaredNorm();
    scatter_t = std::sqrt(scatter_t / std::max<size_t>(1, ej.size() - 1));
    std::printf(
        "joint (ours): observed translation scatter %.4f mm vs predicted %.4f mm (ratio %.2f); "
        "mean error (bias) %.4f mm\n\n",
        scatter_t, pred_t.rms(), pred_t.rms() / scatter_t, mean.tail<3>().norm());
  }
  return 0;
}
