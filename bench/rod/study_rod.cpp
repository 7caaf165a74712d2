// Accuracy study of method R (not a unit test): over seeded trials at a given detection noise,
// the error of the camera-2 extrinsics against the truth, the solver's predicted 1σ and the
// Cramér-Rao bound (the joint covariance at the true parameters with the known noise σ), for
// the closed form, the joint fit with the bias-corrected centroid model, and the joint fit
// with the papers' projected-centre model. Observations are true area centroids + N(0, σ²).
//
//   study_rod [--trials 20] [--noise 0.05] [--placements 1,5] [--cameras 2] [--seed 1]
//
// Prints a Markdown table. Each trial draws its own rig (seeded) and its own noise.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "calib/core/error.hpp"
#include "calib/optim/pose_refinement.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/rod/rod_solver.hpp"

#include "bench/support/command_line.hpp"
#include "bench/support/rod_views.hpp"

namespace {

using namespace spancal;
using namespace spancal::study;

Eigen::Matrix<double, 6, 1> errorVector(const Pose& truth, const Pose& est) {
  const Eigen::AngleAxisd aa(est.rotation() * truth.rotation().transpose());
  Eigen::Matrix<double, 6, 1> e;
  e << aa.axis() * aa.angle(), est.translation() - truth.translation();
  return e;
}

struct Accumulator {
  double rot2 = 0, tr2 = 0;          // squared errors (rad², mm²)
  double pred_rot = 0, pred_tr = 0;  // traces of predicted covariance
  int n = 0;
  void add(const Eigen::Matrix<double, 6, 1>& e) {
    rot2 += e.head<3>().squaredNorm();
    tr2 += e.tail<3>().squaredNorm();
    ++n;
  }
  void addPredicted(const Matrix6d& c) {
    pred_rot += c.topLeftCorner<3, 3>().trace();
    pred_tr += c.bottomRightCorner<3, 3>().trace();
  }
  double rotRms() const { return std::sqrt(rot2 / n) * kRadToArcsec; }
  double trRms() const { return std::sqrt(tr2 / n); }
  double predRot() const { return std::sqrt(pred_rot / n) * kRadToArcsec; }
  double predTr() const { return std::sqrt(pred_tr / n); }
};

}  // namespace

int main(int argc, char** argv) {
  int trials = 20, cameras = 2;
  double noise = 0.05;
  unsigned long seed = 1;
  std::vector<int> placements = {1, 5};
  if (!CommandLine()
           .option("--trials", trials)
           .option("--noise", noise)
           .option("--placements", placements)
           .option("--cameras", cameras)
           .option("--seed", seed)
           .parse(argc, argv))
    return 2;
  if (trials < 2 || noise <= 0 || cameras < 2) {
    std::fprintf(stderr, "need --trials >= 2, --noise > 0, --cameras >= 2\n");
    return 2;
  }

  std::printf(
      "Method R accuracy study: %d trials, %d cameras, detection noise %.3f px "
      "(observations = true area centroids + noise), last camera vs base\n\n",
      trials, cameras, noise);
  std::printf(
      "| placements | solver | rot. error RMS (″) | predicted 1σ (″) | CRB (″) | "
      "error/CRB | transl. error RMS (mm) | predicted 1σ (mm) | CRB (mm) | error/CRB | "
      "predicted/observed |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<double> joint_tr, joint_rot;
  std::vector<std::pair<double, double>> biases;
  try {
    for (int P : placements) {
      Accumulator cf, joint, biased, crb;
      double bias_ss = 0, bias_max = 0;
      int bias_n = 0;
      for (int t = 0; t < trials; ++t) {
        RodSimOptions o;
        o.cameras = cameras;
        o.placements = P;
        o.seed = seed * 100003 + static_cast<unsigned long>(t);
        RodSimulation sim = simulateRodRig(o);
        simulateRodObservations(sim.input, sim.truth, CentreModel::AreaCentroid, noise,
                                o.seed * 7 + 3);
        // Size of the perspective bias on this rig: area centroid vs projected centre.
        const CircleGridTarget target(sim.input.target);
        for (const auto& v : sim.input.views) {
          const RodView where = rodView(sim, v);
          const size_t c = where.camera;
          const Pose& T = where.T_cam_target;
          for (const auto& obs : v.circles) {
            const TargetCircle& tc = target.circle(obs.id);
            const CameraIntrinsics& K = sim.input.cameras[c].intrinsics;
            const double b = (predictCircleCentre(K, tc, T, CentreModel::AreaCentroid) -
                              predictCircleCentre(K, tc, T, CentreModel::ProjectedCentre))
                                 .norm();
            bias_ss += b * b;
            bias_max = std::max(bias_max, b);
            ++bias_n;
          }
        }
        const size_t k = static_cast<size_t>(cameras - 1);
        const Pose& truth = sim.truth.T_base_cam[k];
        const RodSolution c = solveRodClosedForm(sim.input);
        const RodSolution j = refineRodJoint(sim.input, c);
        RodSolveOptions plain;
        plain.centre_model = CentreModel::ProjectedCentre;
        const RodSolution b = solveRodJoint(sim.input, plain);
        cf.add(errorVector(truth, c.extrinsics.cameras[k].T_base_cam));
        joint.add(errorVector(truth, j.extrinsics.cameras[k].T_base_cam));
        joint.addPredicted(j.extrinsics.cameras[k].covariance);
        biased.add(errorVector(truth, b.extrinsics.cameras[k].T_base_cam));
        biased.addPredicted(b.extrinsics.cameras[k].covariance);
        crb.n++;
        crb.addPredicted(rodCramerRaoBound(sim.input, sim.truth, noise)[k]);
      }
      auto row = [&](const char* name, const Accumulator& a, bool predicted) {
        char pr[32] = "—", pt[32] = "—", ratio[48] = "—";
        if (predicted) {
          std::snprintf(pr, sizeof pr, "%.2f", a.predRot());
          std::snprintf(pt, sizeof pt, "%.4f", a.predTr());
          std::snprintf(ratio, sizeof ratio, "%.2f / %.2f", a.predRot() / a.rotRms(),
                        a.predTr() / a.trRms());
        }
        std::printf("| %d | %s | %.2f | %s | %.2f | %.2f | %.4f | %s | %.4f | %.2f | %s |\n", P,
                    name, a.rotRms(), pr, crb.predRot(), a.rotRms() / crb.predRot(), a.trRms(), pt,
                    crb.predTr(), a.trRms() / crb.predTr(), ratio);
      };
      row("closed form (paper's path)", cf, false);
      row("joint, centroid model", joint, true);
      row("joint, projected-centre model", biased, true);
      biases.push_back({std::sqrt(bias_ss / bias_n), bias_max});
      joint_rot.push_back(joint.rotRms());
      joint_tr.push_back(joint.trRms());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "study_rod: %s\n", e.what());
    return 1;
  }
  if (placements.size() >= 2)
    std::printf(
        "\nJoint (centroid model), %d vs %d placements: rotation error RMS ratio %.2f, "
        "translation %.2f (√(%d/%d) = %.2f)\n",
        placements.front(), placements.back(), joint_rot.front() / joint_rot.back(),
        joint_tr.front() / joint_tr.back(), placements.back(), placements.front(),
        std::sqrt(static_cast<double>(placements.back()) / placements.front()));
  for (size_t i = 0; i < biases.size(); ++i)
    std::printf(
        "\nPerspective bias on the %d-placement rigs (true area centroid - projected "
        "centre): RMS %.3f px, max %.3f px",
        placements[i], biases[i].first, biases[i].second);
  std::printf("\n");
  std::printf(
      "\npredicted/observed: rotation / translation. CRB: sqrt(mean trace) of the "
      "Cramér–Rao covariance at the truth; errors: sqrt(mean squared norm).\n");
  return 0;
}
