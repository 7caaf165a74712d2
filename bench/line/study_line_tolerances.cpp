// Accuracy study of method L with real-rig inputs (issue 12; docs/accuracy.md): rendered
// sessions of the paper's rig with the bar placed by hand (as study_line_rendered), whose
// intrinsics and bar spacing, as given to the solver, are drawn from their stated covariance
// around the truth the images were rendered from. For camera 2:
//   exact    — the true inputs, nothing refined (the noise floor);
//   held     — the drawn inputs held fixed, their 1σ in the covariance (consider terms);
//   refined  — the drawn inputs refined with their priors (the default);
// observed RMS error against the RMS predicted 1σ (ratio; goal 0.8-1.25) in rotation and
// translation, and the Cramér-Rao bound of the joint problem with the priors (at the truth, at
// the session's own detection noise), with the first half of the placements and all of them;
// the model-fit gate's false refusals (line_gate.hpp).
//
//   study_line_tolerances [sessions=50] [placements=24] [noise_grey=2.0] [blur_px=0.7]
//                         [supersample=4] [--first N] [--cache DIR] [--render-only] [--diag]
// --cache DIR keeps each session's detections (and the true centroids) in DIR/session_N.txt;
// --first N starts at session N (to split the rendering over processes).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "calib/core/error.hpp"
#include "calib/geometry/disc_projection.hpp"
#include "calib/line/line_detector.hpp"
#include "calib/line/line_gate.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"
#include "calib/optim/covariance.hpp"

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

struct Detected {
  std::vector<TargetView> views;
  std::vector<std::vector<Eigen::Vector2d>> truth;  // true area centroid per view, per point
};

bool readCache(const std::string& path, Detected& d) {
  std::ifstream f(path);
  if (!f) return false;
  size_t nv = 0;
  std::string tag;
  if (!(f >> tag >> nv) || tag != "views") return false;
  for (size_t i = 0; i < nv; ++i) {
    TargetView v;
    size_t np = 0;
    if (!(f >> tag >> v.placement >> v.camera >> np) || tag != "view") return false;
    std::vector<Eigen::Vector2d> t;
    for (size_t k = 0; k < np; ++k) {
      CircleObservation p;
      Eigen::Vector2d x;
      if (!(f >> p.id >> p.centre_px.x() >> p.centre_px.y() >> p.sigma_px >> p.area_px >> x.x() >>
            x.y()))
        return false;
      v.circles.push_back(p);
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
    f << "view " << v.placement << " " << v.camera << " " << v.circles.size() << "\n";
    for (size_t k = 0; k < v.circles.size(); ++k)
      f << v.circles[k].id << " " << v.circles[k].centre_px.x() << " " << v.circles[k].centre_px.y()
        << " " << v.circles[k].sigma_px << " " << v.circles[k].area_px << " " << d.truth[i][k].x()
        << " " << d.truth[i][k].y() << "\n";
  }
  f.close();
  std::rename((path + ".tmp").c_str(), path.c_str());
}

Detected detect(const LineSimSession& sim) {
  const BarTarget target(sim.input.target);
  std::map<std::string, const LineSimCamera*> cam;
  for (const auto& c : sim.truth) cam[c.name] = &c;
  Detected out;
  for (const auto& im : sim.images) {
    const LineSimCamera& c = *cam.at(im.camera);
    LineDetection d;
    try {
      d = detectBar(im.image, target, c.intrinsics, im.camera, im.placement);
    } catch (const SolveError& x) {
      std::fprintf(stderr, "placement %d, %s: %s\n", im.placement, im.camera.c_str(), x.what());
      continue;
    }
    const LineSimPlacement& pl = sim.placements[static_cast<size_t>(im.placement)];
    Pose T_base_target;
    barScene(target, pl, 0, 0, &T_base_target);
    const Pose T = c.T_base_cam.inverse() * T_base_target;
    const auto lin = c.intrinsics.linearArray();
    const auto dist = c.intrinsics.dist.asArray();
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = T.rotation();
    std::vector<Eigen::Vector2d> t;
    for (const auto& p : d.view.circles) {
      double px[2];
      discImageCentroid(lin.data(), dist.data(), R.data(), T.translation().data(),
                        target.position(p.id), 0.0, target.diameter(p.id), px, 64);
      t.emplace_back(px[0], px[1]);
    }
    out.views.push_back(d.view);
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
  const int placements = std::atoi(arg(1, "24"));
  const double noise_grey = std::atof(arg(2, "2.0"));
  const double blur_px = std::atof(arg(3, "0.7"));
  const int supersample = std::atoi(arg(4, "4"));
  // Stated tolerances: a good separate calibration of the paper's 35 mm cameras (f ≈ 5934 px;
  // the same relative focal 1σ as method R's study, 2·10⁻⁴), skew and k2 held; the display's
  // pixel pitch to 10⁻⁴.
  const std::array<double, 10> isig = {1.0, 1.0, 1.0, 1.0, 0, 0.005, 0, 0, 0, 0};
  const double spacing_sigma = 1e-4;
  std::printf(
      "# method L with drawn inputs: %d rendered sessions x %d placements, noise %.1f grey, blur "
      "%.1f px, supersample %d\n\n",
      sessions, placements, noise_grey, blur_px, supersample);
  std::map<std::string, Acc> acc;
  double det2 = 0;
  long det_n = 0;
  int failed = 0;
  for (int trial = first; trial < first + sessions; ++trial) {
    LineSimConfig cfg;
    cfg.seed = 7000 + static_cast<std::uint64_t>(trial);
    cfg.placements = placements;
    cfg.evaluation_placements = 0;
    cfg.noise_px = 0;
    cfg.centre = SimCentreModel::AreaCentroid;
    cfg.free.enabled = true;
    Detected det;
    const std::string path =
        cache.empty() ? "" : cache + "/session_" + std::to_string(trial) + ".txt";
    const bool cached = !path.empty() && readCache(path, det);
    cfg.render = !cached;
    cfg.render_options = RenderOptions{supersample, blur_px, noise_grey, 8, 1, 0, 0};
    LineSimSession sim;
    try {
      sim = simulateLineSession(cfg);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "trial %d: %s\n", trial, e.what());
      continue;
    }
    if (!cached) {
      det = detect(sim);
      if (!path.empty()) writeCache(path, det);
    }
    if (render_only) {
      std::fprintf(stderr, "trial %d rendered\n", trial);
      continue;
    }
    double t2 = 0;
    long tn = 0;
    for (size_t i = 0; i < det.views.size(); ++i)
      for (size_t k = 0; k < det.views[i].circles.size(); ++k) {
        t2 += (det.views[i].circles[k].centre_px - det.truth[i][k]).squaredNorm();
        tn += 2;
      }
    det2 += t2, det_n += tn;
    const double sig = std::sqrt(t2 / static_cast<double>(std::max(1L, tn)));

    for (int used : {placements / 2, placements}) {
      const std::string P = std::to_string(used) + " placements, ";
      LineSolveInput exact = sim.input;
      exact.views.clear();  // the simulation's own (synthetic) views
      for (const auto& v : det.views)
        if (v.placement < used) exact.views.push_back(v);
      std::map<std::string, Pose> T_true;
      for (const auto& c : sim.truth) T_true[c.name] = c.T_base_cam;
      std::vector<BarPlacement> P_true;
      for (const auto& p : sim.placements) P_true.push_back(p.truth);

      // The inputs as given: drawn from the stated covariance around the truth.
      std::mt19937_64 rng(cfg.seed * 31u);
      std::normal_distribution<double> N;
      LineSolveInput given = exact;
      IntrinsicsCovariance C = IntrinsicsCovariance::Zero();
      for (int i = 0; i < 10; ++i)
        C(i, i) = isig[static_cast<size_t>(i)] * isig[static_cast<size_t>(i)];
      for (auto& c : given.cameras) {
        CameraIntrinsics& K = c.intrinsics;
        K.fx += isig[0] * N(rng), K.fy += isig[1] * N(rng), K.cx += isig[2] * N(rng),
            K.cy += isig[3] * N(rng), K.dist.k1 += isig[5] * N(rng);
        given.uncertainty.intrinsics[c.name] = C;
      }
      given.target.spacing_mm *= 1 + spacing_sigma * N(rng);
      given.target.diameter_mm *= given.target.spacing_mm / exact.target.spacing_mm;
      given.target.marker_diameter_mm *= given.target.spacing_mm / exact.target.spacing_mm;
      given.uncertainty.spacing_scale_sigma = spacing_sigma;

      const Pose& truth = T_true.at("cam2");
      try {
        const LineSolveReport ex = solveLineDetailed(exact);
        acc[P + "exact inputs"].add(truth, posesOf(ex.adjusted).at("cam2"),
                                    ex.adjusted.cameras[1].covariance);
        LineSolveOptions held;
        held.bundle.refine_intrinsics = held.bundle.refine_spacing = false;
        const LineSolveReport h = solveLineDetailed(given, held);
        acc[P + "drawn inputs, held (1σ with consider terms)"].add(
            truth, posesOf(h.adjusted).at("cam2"), h.adjusted.cameras[1].covariance);
        const LineSolveReport r = solveLineDetailed(given);
        Acc& ar = acc[P + "drawn inputs, refined (default)"];
        ar.add(truth, posesOf(r.adjusted).at("cam2"), r.adjusted.cameras[1].covariance);
        const LineGate gate = checkLineModelFit(given, r);
        if (!gate.pass) {
          ++ar.refused;
          std::fprintf(stderr, "trial %d, %d placements refused: %s\n", trial, used,
                       gate.message().c_str());
        }
        const BarTarget target(exact.target);
        LineUncertainty u = given.uncertainty;
        acc[P + "CRB with the priors (at the truth)"].addPredicted(
            lineCramerRao(target, exact.cameras, "cam1", exact.views, T_true, P_true, sig, true, u)
                .at("cam2"));
        acc[P + "CRB, exact inputs"].addPredicted(
            lineCramerRao(target, exact.cameras, "cam1", exact.views, T_true, P_true, sig, true)
                .at("cam2"));
        if (diag) {
          const PoseDifference d = poseDifference(truth, posesOf(r.adjusted).at("cam2"));
          const Matrix6d& Cr = r.adjusted.cameras[1].covariance;
          std::fprintf(
              stderr,
              "trial %d, %d pl: det %.5f px, exact σ0 %.5f, held σ0 %.5f, refined σ0 %.5f (%d "
              "passes); refined %.2f″ %.4f mm, 1σ %.2f″ %.4f mm; budget noise %.4f "
              "intrinsics %.4f spacing %.4f mm\n",
              trial, used, sig, ex.adjusted.sigma0_px, h.adjusted.sigma0_px, r.adjusted.sigma0_px,
              r.refined.passes, d.rotation_arcsec, d.translation_mm,
              std::sqrt(Cr.topLeftCorner<3, 3>().trace()) * kRadToArcsec,
              std::sqrt(Cr.bottomRightCorner<3, 3>().trace()),
              r.budget.empty() ? 0 : r.budget[0].noise_mm,
              r.budget.empty() ? 0 : r.budget[0].intrinsics_mm,
              r.budget.empty() ? 0 : r.budget[0].target_mm);
        }
      } catch (const std::exception& e) {
        ++failed;
        std::fprintf(stderr, "trial %d: %s\n", trial, e.what());
      }
    }
    std::fprintf(stderr, "trial %d done\n", trial);
  }
  if (render_only) return 0;
  std::printf("detection error vs true area centroid: %.4f px RMS per axis; %d sessions failed\n\n",
              std::sqrt(det2 / static_cast<double>(std::max(1L, det_n))), failed);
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
