// Accuracy study of method R with real-rig inputs (issue 12; docs/accuracy.md): rendered
// sessions whose intrinsics, rod offset and plate scale, as given to the solver, are drawn from
// their stated covariance around the truth the images were rendered from. For 5 and 10
// attitude-varied placements it compares, for camera 2:
//   exact    — the true inputs, nothing refined (the noise floor);
//   held     — the drawn inputs held fixed, their 1σ in the covariance (consider terms);
//   refined  — the drawn inputs refined with their priors (the default);
// observed RMS error against the RMS predicted 1σ (ratio; goal 0.8-1.25), per axis group
// (rotation, translation), the Cramér-Rao bound of the joint problem with the priors, and the
// model-fit gate's false refusals.
//
//   study_rod_tolerances [sessions=50] [noise_grey=2.0] [blur_px=0.8] [supersample=4]
//                        [--first N] [--cache DIR] [--render-only] [--diag]
// --cache DIR keeps each session's detections (and the true centroids) in DIR/session_N.txt and
// reads them back when present, so a solver change is re-measured on the same detections
// without rendering again; --first N starts at session N (split the rendering over processes),
// --render-only stops after detection; --diag prints per-session figures on stderr.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "calib/detect/circle_grid_detector.hpp"
#include "calib/geometry/disc_projection.hpp"
#include "calib/render/render.hpp"
#include "calib/rod/rod_gate.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/rod/rod_solver.hpp"

using namespace spancal;

namespace {

struct Acc {
  double rot2 = 0, tr2 = 0, prot2 = 0, ptr2 = 0;
  int n = 0, refused = 0;
  void add(const Pose& truth, const Pose& est, const Matrix6d& C) {
    const PoseDifference d = poseDifference(truth, est);
    rot2 += d.rotation_arcsec * d.rotation_arcsec;
    tr2 += d.translation_mm * d.translation_mm;
    addPredicted(C);
  }
  void addPredicted(const Matrix6d& C) {
    prot2 += C.topLeftCorner<3, 3>().trace() * kRadToArcsec * kRadToArcsec;
    ptr2 += C.bottomRightCorner<3, 3>().trace();
    ++n;
  }
  double rot() const { return std::sqrt(rot2 / n); }
  double tr() const { return std::sqrt(tr2 / n); }
  double prot() const { return std::sqrt(prot2 / n); }
  double ptr() const { return std::sqrt(ptr2 / n); }
};

// One session's detections with the true area centroid of every detected circle.
struct Detected {
  std::vector<TargetView> views;
  std::vector<std::vector<Eigen::Vector2d>> truth;  // per view, per circle
};

std::string cachePath(const std::string& dir, int session) {
  return dir + "/session_" + std::to_string(session) + ".txt";
}

bool readCache(const std::string& path, Detected& d) {
  std::ifstream f(path);
  if (!f) return false;
  size_t nv = 0;
  std::string tag;
  if (!(f >> tag >> nv) || tag != "views") return false;
  for (size_t i = 0; i < nv; ++i) {
    TargetView v;
    size_t nc = 0;
    if (!(f >> tag >> v.placement >> v.group >> v.camera >> nc) || tag != "view") return false;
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

void writeCache(const std::string& path, const Detected& d) {
  std::ofstream f(path + ".tmp");
  f.precision(17);
  f << "views " << d.views.size() << "\n";
  for (size_t i = 0; i < d.views.size(); ++i) {
    const TargetView& v = d.views[i];
    f << "view " << v.placement << " " << v.group << " " << v.camera << " " << v.circles.size()
      << "\n";
    for (size_t k = 0; k < v.circles.size(); ++k) {
      const CircleObservation& o = v.circles[k];
      f << o.id << " " << o.centre_px.x() << " " << o.centre_px.y() << " " << o.sigma_px << " "
        << o.area_px << " " << d.truth[i][k].x() << " " << d.truth[i][k].y() << "\n";
    }
  }
  f.close();
  std::rename((path + ".tmp").c_str(), path.c_str());
}

Detected renderAndDetect(const RodSimulation& sim, const RodSimOptions& o, double noise_grey,
                         double blur_px, int supersample) {
  const CircleGridTarget target(sim.input.target);
  const PlanarScene scene = sceneFromCircleGrid(target);
  Detected out;
  for (const TargetView& v : sim.input.views) {
    const size_t cam = v.camera == sim.input.cameras[0].name ? 0 : 1;
    const auto& intr = sim.input.cameras[cam].intrinsics;
    const int group = v.group >= 0 ? v.group : sim.input.rod.camera_group.at(v.camera);
    const Pose T = sim.truth.T_base_cam[cam].inverse() * sim.truth.T_base_rod.at(v.placement) *
                   Pose(Eigen::Translation3d(sim.input.rod.offset(group)));
    RenderOptions ro;
    ro.seed = o.seed * 7919u + static_cast<uint64_t>(v.placement) * 13u + cam;
    ro.noise_sigma = noise_grey;
    ro.blur_sigma_px = blur_px;
    ro.supersample = supersample;
    const cv::Mat img = render(intr, T, scene, ro);
    CircleGridDetectorOptions dopt;
    dopt.camera = intr;
    const CircleGridDetection d = detectCircleGrid(img, target, dopt);
    if (!d.found()) continue;
    TargetView rv = v;
    rv.group = group;
    std::vector<Eigen::Vector2d> t;
    const auto lin = intr.linearArray();
    const auto dist = intr.dist.asArray();
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = T.rotation();
    for (const auto& c : d.circles) {
      rv.circles.push_back({c.id, c.centre_px, c.centre_sigma_px, c.area_px});
      const auto& tc = target.circle(c.id);
      double px[2];
      discImageCentroid(lin.data(), dist.data(), R.data(), T.translation().data(),
                        tc.centre_target.x(), tc.centre_target.y(), tc.diameter_mm, px);
      t.emplace_back(px[0], px[1]);
    }
    out.views.push_back(rv);
    out.truth.push_back(t);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> pos;
  std::string cache;
  int first = 0;
  bool render_only = false, diag = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--cache" && i + 1 < argc)
      cache = argv[++i];
    else if (a == "--first" && i + 1 < argc)
      first = std::atoi(argv[++i]);
    else if (a == "--render-only")
      render_only = true;
    else if (a == "--diag")
      diag = true;
    else
      pos.push_back(a);
  }
  auto arg = [&](size_t k, const char* d) { return k < pos.size() ? pos[k].c_str() : d; };
  const int sessions = std::atoi(arg(0, "50"));
  const double noise_grey = std::atof(arg(1, "2.0"));
  const double blur_px = std::atof(arg(2, "0.8"));
  const int supersample = std::atoi(arg(3, "4"));
  // Stated tolerances (issue 12): a good separate intrinsics calibration, drilled pins, a plate.
  const std::array<double, 10> isig = {0.3, 0.3, 0.3, 0.3, 0, 0.001, 0, 0.0002, 0.0002, 0};
  const double offset_sigma = 0.02, scale_sigma = 1e-4;
  std::printf(
      "# method R with drawn inputs: %d rendered sessions, noise %.1f grey, blur %.1f px\n\n",
      sessions, noise_grey, blur_px);
  std::map<std::string, Acc> acc;
  double det2 = 0, pred2 = 0;
  long det_n = 0;
  for (int trial = first; trial < first + sessions; ++trial) {
    RodSimOptions o;
    o.cameras = 2;
    o.placements = 10;
    o.seed = 5000 + static_cast<uint64_t>(trial);
    o.tilt_max_deg = 3;  // attitude-varied: tilts as well as rolls about the rod
    RodSimulation sim;
    try {
      sim = simulateRodRig(o);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "trial %d: %s\n", trial, e.what());
      continue;
    }
    Detected det;
    if (cache.empty() || !readCache(cachePath(cache, trial), det)) {
      det = renderAndDetect(sim, o, noise_grey, blur_px, supersample);
      if (!cache.empty()) writeCache(cachePath(cache, trial), det);
    }
    if (render_only) {
      std::fprintf(stderr, "trial %d rendered\n", trial);
      continue;
    }
    double tdet2 = 0;
    long tdet_n = 0;
    for (size_t i = 0; i < det.views.size(); ++i)
      for (size_t k = 0; k < det.views[i].circles.size(); ++k) {
        tdet2 += (det.views[i].circles[k].centre_px - det.truth[i][k]).squaredNorm();
        pred2 += 2 * std::pow(det.views[i].circles[k].sigma_px, 2);
        tdet_n += 2;
      }
    det2 += tdet2;
    det_n += tdet_n;
    const std::vector<TargetView>& views = det.views;
    // The inputs as given: drawn from the stated covariance around the truth.
    std::mt19937_64 rng(o.seed * 31u);
    std::normal_distribution<double> N;
    RodInput given = sim.input;
    for (auto& c : given.cameras) {
      CameraIntrinsics& K = c.intrinsics;
      K.fx += isig[0] * N(rng), K.fy += isig[1] * N(rng), K.cx += isig[2] * N(rng),
          K.cy += isig[3] * N(rng);
      K.dist.k1 += isig[5] * N(rng), K.dist.p1 += isig[7] * N(rng), K.dist.p2 += isig[8] * N(rng);
    }
    for (size_t g = 1; g < given.rod.group_offsets_mm.size(); ++g)
      given.rod.group_offsets_mm[g] += offset_sigma * N(rng);
    const double s = 1 + scale_sigma * N(rng);
    for (double* v :
         {&given.target.pitch_x_mm, &given.target.pitch_y_mm, &given.target.large_diameter_mm,
          &given.target.normal_diameter_mm, &given.target.small_diameter_mm})
      *v *= s;
    IntrinsicsCovariance C = IntrinsicsCovariance::Zero();
    for (int i = 0; i < 10; ++i)
      C(i, i) = isig[static_cast<size_t>(i)] * isig[static_cast<size_t>(i)];
    given.uncertainty.intrinsics.assign(given.cameras.size(), C);
    given.uncertainty.group_offset_sigma_mm.assign(given.rod.group_offsets_mm.size(), 0);
    for (size_t g = 1; g < given.rod.group_offsets_mm.size(); ++g)
      given.uncertainty.group_offset_sigma_mm[g] = offset_sigma;
    given.uncertainty.plate_scale_sigma = scale_sigma;

    for (int placements : {5, 10}) {
      std::vector<TargetView> used;
      for (const auto& v : views)
        if (v.placement < placements) used.push_back(v);
      const std::string P = std::to_string(placements) + " placements, ";
      RodInput exact = sim.input;
      exact.views = used;
      RodInput g = given;
      g.views = used;
      try {
        const RodSolution ex = solveRodJoint(exact);
        acc[P + "exact inputs"].add(sim.truth.T_base_cam[1], ex.parameters.T_base_cam[1],
                                    ex.extrinsics.cameras[1].covariance);
        RodSolveOptions held;
        held.refine_intrinsics = held.refine_rod_offsets = held.refine_plate_scale = false;
        const RodSolution h = solveRodJoint(g, held);
        acc[P + "drawn inputs, held (1σ with consider terms)"].add(
            sim.truth.T_base_cam[1], h.parameters.T_base_cam[1],
            h.extrinsics.cameras[1].covariance);
        const RodSolution r = solveRodJoint(g);
        Acc& a = acc[P + "drawn inputs, refined (default)"];
        a.add(sim.truth.T_base_cam[1], r.parameters.T_base_cam[1],
              r.extrinsics.cameras[1].covariance);
        const RodGate gate = checkRodModelFit(g, r);
        if (!gate.pass) {
          ++a.refused;
          std::fprintf(stderr, "trial %d, %d placements refused: %s\n", trial, placements,
                       gate.message().c_str());
        }
        // Cramér-Rao bound of the joint problem with the priors, at the truth, at this
        // session's detection noise.
        const double sig = std::sqrt(tdet2 / static_cast<double>(std::max(1L, tdet_n)));
        acc[P + "CRB with the priors (at the truth)"].addPredicted(
            rodCramerRaoBound(g, sim.truth, sig)[1]);
        if (diag) {
          const PoseDifference d =
              poseDifference(sim.truth.T_base_cam[1], r.parameters.T_base_cam[1]);
          const Matrix6d& Cr = r.extrinsics.cameras[1].covariance;
          std::fprintf(stderr,
                       "trial %d, %d pl: det %.5f px, exact σ0 %.5f, refined σ0 %.5f (σ_d %.5f, "
                       "%d passes), gate %.5f pred; refined %.2f″ %.4f mm, 1σ %.2f″ %.4f mm\n",
                       trial, placements, sig, ex.extrinsics.sigma0_px, r.extrinsics.sigma0_px,
                       r.refined.residual_sigma_px, r.refined.passes, gate.predicted_sigma_px,
                       d.rotation_arcsec, d.translation_mm,
                       std::sqrt(Cr.topLeftCorner<3, 3>().trace()) * kRadToArcsec,
                       std::sqrt(Cr.bottomRightCorner<3, 3>().trace()));
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "trial %d, %d placements: %s\n", trial, placements, e.what());
      }
    }
    std::fprintf(stderr, "trial %d done\n", trial);
  }
  if (render_only) return 0;
  std::printf(
      "detection error vs true area centroid: %.4f px RMS per axis (detector's predicted σ: "
      "%.4f px RMS)\n\n",
      std::sqrt(det2 / static_cast<double>(std::max(1L, det_n))),
      std::sqrt(pred2 / static_cast<double>(std::max(1L, det_n))));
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
  return 0;
}
