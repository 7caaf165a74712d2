// Method L on rendered images of the paper's rig, the bar placed freely by hand: renderer
// (calib/render) -> bar detector (line_detector.hpp) -> solver (line_solver.hpp), against the
// rig the images were rendered from and the Cramer-Rao bound at the noise the detector shows
// in the same images. Also runs the paper's own pipeline (projected-centre model, 3-point
// cross-ratio, essential matrix, its bundle adjustment) on the same detections.
//
//   study_line_rendered [trials=20] [noise_grey=2.0] [blur_px=0.7] [placements=40]
//                       [supersample=16] [first_trial=0]
//
// Trials are seeded by their index, so a study may run in parts (first_trial) on several
// cores; each part also prints RAW lines that bench/line/merge_study_line_rendered.py sums.
// Prints Markdown for docs/accuracy.md: the detector's per-point error against the true area
// centroid of each disc image (split by disc size, camera, display tilt towards the camera and
// image position), the size of the perspective bias (area centroid - projected centre), and
// the extrinsics' error per estimator with its predicted 1 sigma and the bound.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "calib/core/error.hpp"
#include "calib/line/line_detector.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"

#include "bench/support/command_line.hpp"
#include "bench/support/line_sessions.hpp"

using namespace spancal;
using namespace spancal::study;

namespace {

struct Stats {
  double s = 0, ss = 0;
  int n = 0;
  double v_last = 0;
  void add(double x) { s += x, ss += x * x, ++n, v_last = x; }
  double mean() const { return n ? s / n : 0; }
  double rms() const { return n ? std::sqrt(ss / n) : 0; }
  double sd() const { return n > 1 ? std::sqrt(std::max(0.0, (ss - s * s / n) / (n - 1))) : 0; }
};

// Per-axis signed errors (u, v) of a class of points.
struct Axes {
  Stats u, v;
  void add(const Eigen::Vector2d& e) { u.add(e.x()), v.add(e.y()); }
};

// Error of an estimate of T_base_cam2, base-frame components: rotation vector (arcsec) and
// translation (mm).
Eigen::Matrix<double, 6, 1> errorVector(const Pose& truth, const Pose& est) {
  const Eigen::AngleAxisd aa(est.rotation() * truth.rotation().transpose());
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = aa.axis() * aa.angle() * kRadToArcsec;
  e.tail<3>() = est.translation() - truth.translation();
  return e;
}

struct Estimator {
  std::string name;
  // (edge-ellipse detections, grey-moment detections)
  std::function<LineSolveReport(const LineSolveInput&, const LineSolveInput&)> solve;
  std::vector<Eigen::Matrix<double, 6, 1>> err;
  Stats pred_rot, pred_tr, sigma0, ms;
  int failed = 0;
};

double rmsNorm(const std::vector<Eigen::Matrix<double, 6, 1>>& e, int first) {
  double s = 0;
  for (const auto& x : e) s += x.segment<3>(first).squaredNorm();
  return e.empty() ? 0 : std::sqrt(s / static_cast<double>(e.size()));
}

}  // namespace

int main(int argc, char** argv) {
  int trials = 20, placements = 40, supersample = 16, first_trial = 0;
  double noise_grey = 2.0, blur_px = 0.7;
  if (!CommandLine()
           .positional("trials", trials)
           .positional("noise_grey", noise_grey)
           .positional("blur_px", blur_px)
           .positional("placements", placements)
           .positional("supersample", supersample)
           .positional("first_trial", first_trial)
           .parse(argc, argv))
    return 2;

  std::vector<Estimator> est;
  auto add = [&](const std::string& name, auto f) { est.push_back({name, f, {}, {}, {}, {}, {}}); };
  add("spancal (area-centroid model, roll per placement)",
      [](const LineSolveInput& in, const LineSolveInput&) { return solveLineDetailed(in); });
  add("projected-centre model (spancal before; all-point completion)",
      [](const LineSolveInput& in, const LineSolveInput&) {
        LineSolveOptions o;
        o.bundle.disc_centroid_model = false;
        return solveLineDetailed(in, o);
      });
  add("area-centroid model, former roll prior (0.35)",
      [](const LineSolveInput& in, const LineSolveInput&) {
        LineSolveOptions o;
        o.bundle.roll_prior_rad = 0.35;
        return solveLineDetailed(in, o);
      });
  add("spancal on grey-moment centres",
      [](const LineSolveInput&, const LineSolveInput& grey) { return solveLineDetailed(grey); });
  add("paper: projected centre, 3-point cross-ratio, essential + BA",
      [](const LineSolveInput& in, const LineSolveInput&) {
        LineSolveOptions o;
        o.linear.completion = CompletionMethod::CrossRatio3;
        o.bundle.disc_centroid_model = false;
        return solveLineDetailed(in, o);
      });

  // Detector error classes.
  std::map<std::string, Axes> det;   // detected - true area centroid
  std::map<std::string, Axes> bias;  // true area centroid - projected centre
  Stats det_sigma, det_sigma_grey, crb_pt_rot, crb_pt_tr, crb_disc_rot, crb_disc_tr, render_ms,
      detect_ms;
  int refused = 0, points = 0;

  int done = 0;
  auto print = [&](FILE* out) {
    const int trials_done = done;
    std::fprintf(
        out,
        "## Method L on rendered images: %d trials x %d free placements, noise %.1f grey, blur "
        "%.2f px, supersample %d\n\n",
        trials_done, placements, noise_grey, blur_px, supersample);
    std::fprintf(
        out,
        "%d points detected, %d views refused; rendering %.0f ms per trial, detection %.1f ms per "
        "image.\n\n",
        points, refused, render_ms.mean(), detect_ms.mean());
    std::fprintf(out,
                 "### Detector against the true area centroid, and the perspective bias (px)\n\n"
                 "| points | n | detected - centroid: mean u | mean v | RMS u | RMS v | centroid - "
                 "projected "
                 "centre: mean u | mean v | RMS |\n|---|---|---|---|---|---|---|---|---|\n");
    for (const auto& [k, a] : det) {
      const Axes& b = bias.at(k);
      std::fprintf(out, "| %s | %d | %+.4f | %+.4f | %.4f | %.4f | %+.4f | %+.4f | %.4f |\n",
                   k.c_str(), a.u.n, a.u.mean(), a.v.mean(), a.u.rms(), a.v.rms(), b.u.mean(),
                   b.v.mean(), std::sqrt(b.u.rms() * b.u.rms() + b.v.rms() * b.v.rms()));
    }
    std::fprintf(
        out,
        "\nDetector noise per coordinate (RMS over trials of each trial's RMS): edge ellipse %.4f "
        "px, grey moments %.4f px.\n\n",
        det_sigma.rms(), det_sigma_grey.rms());
    std::fprintf(
        out,
        "### Extrinsics of camera 2 against the truth\n\n"
        "| estimator | rotation RMS (\") | translation RMS (mm) | predicted 1σ (\", mm) | "
        "mean rotation error x, y, z (\") | mean translation error x, y, z (mm) | σ0 (px) | "
        "ms |\n|---|---|---|---|---|---|---|---|\n");
    for (const auto& e : est) {
      Eigen::Matrix<double, 6, 1> m = Eigen::Matrix<double, 6, 1>::Zero();
      for (const auto& x : e.err) m += x / static_cast<double>(e.err.size());
      std::fprintf(
          out,
          "| %s%s | %.2f | %.4f | %.2f, %.4f | %+.2f, %+.2f, %+.2f | %+.4f, %+.4f, %+.4f | %.4f | "
          "%.0f |\n",
          e.name.c_str(), e.failed ? (" (" + std::to_string(e.failed) + " failed)").c_str() : "",
          rmsNorm(e.err, 0), rmsNorm(e.err, 3), e.pred_rot.rms(), e.pred_tr.rms(), m[0], m[1], m[2],
          m[3], m[4], m[5], e.sigma0.rms(), e.ms.mean());
    }
    std::fprintf(
        out,
        "| Cramér–Rao bound, projected-centre model, at the detector's noise | %.2f | %.4f "
        "| | | | | |\n",
        crb_pt_rot.rms(), crb_pt_tr.rms());
    std::fprintf(
        out,
        "| Cramér–Rao bound, area-centroid model (roll per placement) | %.2f | %.4f | | | | "
        "| |\n\n",
        crb_disc_rot.rms(), crb_disc_tr.rms());
    std::fprintf(
        out,
        "Mean errors are over trials; a mean many times RMS/sqrt(%d) = %.2f x RMS is a bias.\n",
        trials_done, 1 / std::sqrt(static_cast<double>(trials_done)));
  };

  for (int trial = first_trial; trial < first_trial + trials; ++trial) {
    const LineSimConfig cfg =
        renderedFreeSession(trial, placements, noise_grey, blur_px, supersample);
    const auto t0 = std::chrono::steady_clock::now();
    const LineSimSession sim = simulateLineSession(cfg);
    const auto t1 = std::chrono::steady_clock::now();
    render_ms.add(std::chrono::duration<double, std::milli>(t1 - t0).count());
    const BarTarget target(sim.input.target);

    LineSolveInput in = sim.input, in_grey = sim.input;
    in.views.clear();
    in_grey.views.clear();
    std::map<std::string, const LineSimCamera*> cam;
    for (const auto& c : sim.truth) cam[c.name] = &c;
    Stats trial_sigma, trial_sigma_grey;
    LineDetectorOptions grey_options;
    grey_options.blobs.method = CentreMethod::GreyMoments;
    for (const auto& im : sim.images) {
      const LineSimCamera& c = *cam.at(im.camera);
      LineDetection d, g;
      try {
        d = detectBar(im.image, target, c.intrinsics, im.camera, im.placement);
        g = detectBar(im.image, target, c.intrinsics, im.camera, im.placement, grey_options);
      } catch (const SolveError& x) {
        ++refused;
        std::fprintf(stderr, "trial %d: %s\n", trial, x.what());
        continue;
      }
      in.views.push_back(d.view);
      in_grey.views.push_back(g.view);
      const Pose T = barInCamera(target, sim.placements[static_cast<size_t>(im.placement)], c);
      // Display tilt seen from this camera: angle between its normal and the ray to the bar.
      const Eigen::Vector3d n_cam = T.linear().col(2);
      const Eigen::Vector3d mid = T * Eigen::Vector3d(0.5 * target.length(), 0, 0);
      const double tilt =
          std::acos(std::min(1.0, std::abs(n_cam.dot(mid.normalized())))) * 180 / M_PI;
      const char* tilt_bin = tilt < 15   ? "tilt < 15°"
                             : tilt < 30 ? "tilt 15-30°"
                             : tilt < 45 ? "tilt 30-45°"
                                         : "tilt >= 45°";
      for (size_t k = 0; k < d.view.circles.size(); ++k) {
        const auto& p = d.view.circles[k];
        const double x = target.position(p.id);
        const Eigen::Vector2d truth = trueBarCentroid(c.intrinsics, T, x, target.diameter(p.id));
        const Eigen::Vector2d proj = c.intrinsics.project(T * Eigen::Vector3d(x, 0, 0));
        const Eigen::Vector2d err = p.centre_px - truth;
        const double r = (p.centre_px - Eigen::Vector2d(c.intrinsics.cx, c.intrinsics.cy)).norm();
        const std::string size = target.isMarker(p.id) ? "9 mm markers" : "6 mm discs";
        for (const std::string& key : {std::string("all"), size, im.camera, std::string(tilt_bin),
                                       std::string(r < 300 ? "r < 300 px" : "r >= 300 px")}) {
          det["edge ellipse: " + key].add(err);
          bias["edge ellipse: " + key].add(truth - proj);
        }
        trial_sigma.add(err.x());
        trial_sigma.add(err.y());
        ++points;
        for (const auto& q : g.view.circles)
          if (q.id == p.id) {
            const Eigen::Vector2d eg = q.centre_px - truth;
            for (const std::string& key : {std::string("all"), size}) {
              det["grey moments: " + key].add(eg);
              bias["grey moments: " + key].add(truth - proj);
            }
            trial_sigma_grey.add(eg.x());
            trial_sigma_grey.add(eg.y());
          }
      }
    }
    const auto t2 = std::chrono::steady_clock::now();
    detect_ms.add(std::chrono::duration<double, std::milli>(t2 - t1).count() /
                  static_cast<double>(sim.images.size()));
    const double sigma = trial_sigma.rms();
    det_sigma.add(sigma);
    det_sigma_grey.add(trial_sigma_grey.rms());

    std::map<std::string, Pose> T_true;
    for (const auto& c : sim.truth) T_true[c.name] = c.T_base_cam;
    std::vector<BarPlacement> P_true;
    for (const auto& p : sim.placements) P_true.push_back(p.truth);
    const auto crb_pt = lineCramerRao(target, in.cameras, "cam1", in.views, T_true, P_true, sigma);
    crb_pt_rot.add(std::sqrt(crb_pt.at("cam2").topLeftCorner<3, 3>().trace()) * kRadToArcsec);
    crb_pt_tr.add(std::sqrt(crb_pt.at("cam2").bottomRightCorner<3, 3>().trace()));
    const auto crb_d =
        lineCramerRao(target, in.cameras, "cam1", in.views, T_true, P_true, sigma, true);
    crb_disc_rot.add(std::sqrt(crb_d.at("cam2").topLeftCorner<3, 3>().trace()) * kRadToArcsec);
    crb_disc_tr.add(std::sqrt(crb_d.at("cam2").bottomRightCorner<3, 3>().trace()));

    std::printf("RAW crb %d %.9g %.9g %.9g %.9g %.9g %.9g\n", trial, crb_pt_rot.v_last,
                crb_pt_tr.v_last, crb_disc_rot.v_last, crb_disc_tr.v_last, sigma,
                trial_sigma_grey.rms());
    for (auto& e : est) {
      try {
        const auto s0 = std::chrono::steady_clock::now();
        const LineSolveReport rep = e.solve(in, in_grey);
        e.ms.add(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - s0)
                     .count());
        e.err.push_back(errorVector(T_true.at("cam2"), posesOf(rep.adjusted).at("cam2")));
        const auto& cov = rep.adjusted.cameras[1].covariance;
        e.pred_rot.add(std::sqrt(cov.topLeftCorner<3, 3>().trace()) * kRadToArcsec);
        e.pred_tr.add(std::sqrt(cov.bottomRightCorner<3, 3>().trace()));
        e.sigma0.add(rep.adjusted.sigma0_px);
        const auto& x = e.err.back();
        std::printf("RAW est %d %d %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n", trial,
                    static_cast<int>(&e - est.data()), x[0], x[1], x[2], x[3], x[4], x[5],
                    e.pred_rot.v_last, e.pred_tr.v_last, rep.adjusted.sigma0_px, e.ms.v_last);
      } catch (const std::exception& x) {
        ++e.failed;
        std::fprintf(stderr, "trial %d, %s: %s\n", trial, e.name.c_str(), x.what());
      }
    }
    ++done;
    if (done % 5 == 0 && done < trials) print(stderr);
    std::fprintf(stderr, "trial %d: sigma %.4f px, %s %.2f\" / %s %.2f\"\n", trial, sigma,
                 est[0].name.c_str(), est[0].err.empty() ? 0.0 : est[0].err.back().head<3>().norm(),
                 est[1].name.c_str(),
                 est[1].err.empty() ? 0.0 : est[1].err.back().head<3>().norm());
  }

  print(stdout);
  for (size_t i = 0; i < est.size(); ++i) std::printf("RAW name %zu %s\n", i, est[i].name.c_str());
  for (const auto& [k, a] : det) {
    const Axes& b = bias.at(k);
    std::printf("RAW cls %s|%d %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n", k.c_str(), a.u.n, a.u.s,
                a.v.s, a.u.ss, a.v.ss, b.u.s, b.v.s, b.u.ss, b.v.ss);
  }
  return 0;
}
