// Centre-estimator study (issue 2): GreyMoments vs EdgeEllipse against the exact area centroid
// of each imaged disc, on rendered frames of method R's rig. Prints one table row per
// condition: bias (mean error vector length), RMS and max error, and the detector's predicted
// 1σ. Conditions: noise 0.5 / 1 / 3 grey levels (8-bit scale), blur 0.5 / 1 / 1.5 px, 8 and
// 16 bit, tilt 17° / 46°, gain 0.65-1.35 across the image, both polarities, `--seeds` frames each.
// Each row also scores the detector as it was before issue 23 (bench/detect/baseline) on the
// same frames (rms_old, max_old) and gives the largest centre difference between the two
// (d_max); the last lines are the RMS over all conditions, new and old, per method.
#include <opencv2/core.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "bench/detect/baseline/baseline.hpp"
#include "calib/detect/blob.hpp"
#include "calib/render/disc_image.hpp"
#include "calib/render/render.hpp"
#include "tests/calib/render/rig.hpp"

using namespace spancal;

namespace {

const Blob* nearest(const std::vector<Blob>& blobs, const Eigen::Vector2d& p) {
  const Blob* best = nullptr;
  double bd = 2;  // px: anything further is not this disc
  for (const auto& b : blobs)
    if ((b.centre_px - p).norm() < bd) {
      bd = (b.centre_px - p).norm();
      best = &b;
    }
  return best;
}

struct Stats {
  double sx = 0, sy = 0, s2 = 0, mx = 0, p2 = 0;
  int n = 0;
  void add(const Eigen::Vector2d& e, double sigma) {
    sx += e.x();
    sy += e.y();
    s2 += e.squaredNorm();
    mx = std::max(mx, e.norm());
    p2 += 2 * sigma * sigma;
    ++n;
  }
  void add(const Stats& o) {
    sx += o.sx, sy += o.sy, s2 += o.s2, p2 += o.p2, n += o.n;
    mx = std::max(mx, o.mx);
  }
  double rms() const { return std::sqrt(s2 / std::max(1, n)); }
};

}  // namespace

int main(int argc, char** argv) {
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 2;
  cv::setNumThreads(1);
  const CameraIntrinsics cam = testrig::referenceCamera();
  std::printf("%-5s %5s %3s %5s %4s %-8s %6s %8s %8s %8s %8s %8s %8s %8s\n", "pol", "tilt", "bit",
              "noise", "blur", "method", "n", "bias", "rms", "max", "pred", "rms_old", "max_old",
              "d_max");
  Stats total_new[2], total_old[2];
  double d_all[2] = {0, 0};
  for (Polarity pol : {Polarity::WhiteOnBlack, Polarity::BlackOnWhite})
    for (double tilt : {0.3, 0.8})
      for (int bits : {8, 16})
        for (double noise : {0.5, 1.0, 3.0})
          for (double blur : {0.5, 1.0, 1.5}) {
            CircleGridTargetConfig cfg;
            cfg.polarity = pol;
            const CircleGridTarget tg(cfg);
            PlanarScene scene = sceneFromCircleGrid(tg);
            (pol == Polarity::WhiteOnBlack ? scene.disc_level : scene.plate_level) = 0.65;
            for (CentreMethod m : {CentreMethod::GreyMoments, CentreMethod::EdgeEllipse}) {
              Stats now, old;
              double d_max = 0;
              for (int seed = 1; seed <= seeds; ++seed) {
                const Pose T =
                    testrig::targetPose(780 + 20 * seed, tilt, 0.3 + seed, 0.1 * seed, 10, -20);
                RenderOptions o;
                o.bit_depth = bits;
                o.noise_sigma = noise * (bits == 16 ? 257 : 1);
                o.blur_sigma_px = blur;
                o.gain_x = 0.4;
                o.gain_y = -0.3;
                o.seed = static_cast<uint64_t>(seed);
                const cv::Mat img = render(cam, T, scene, o);
                BlobOptions bo;
                bo.method = m;
                const auto blobs = detectBlobs(img, pol, bo);
                const auto blobs_old = baseline::detectBlobs(img, pol, bo);
                for (const auto& c : tg.circles()) {
                  const DiscImage gt = imageOfDisc(cam, T, {c.centre_target, c.diameter_mm});
                  const Blob* b = nearest(blobs, gt.centroid_px);
                  const Blob* a = nearest(blobs_old, gt.centroid_px);
                  if (b) now.add(b->centre_px - gt.centroid_px, b->centre_sigma_px);
                  if (a) old.add(a->centre_px - gt.centroid_px, a->centre_sigma_px);
                  if (a && b) d_max = std::max(d_max, (b->centre_px - a->centre_px).norm());
                }
              }
              const int k = m == CentreMethod::GreyMoments ? 0 : 1;
              total_new[k].add(now);
              total_old[k].add(old);
              d_all[k] = std::max(d_all[k], d_max);
              std::printf(
                  "%-5s %5.0f %3d %5.1f %4.1f %-8s %6d %8.4f %8.4f %8.4f %8.4f %8.4f %8.4f "
                  "%8.1e%s\n",
                  pol == Polarity::WhiteOnBlack ? "WoB" : "BoW", tilt * 180 / M_PI, bits, noise,
                  blur, k == 0 ? "moments" : "ellipse", now.n,
                  std::hypot(now.sx / now.n, now.sy / now.n), now.rms(), now.mx,
                  std::sqrt(now.p2 / now.n), old.rms(), old.mx, d_max,
                  now.n == old.n ? "" : "  (circle counts differ)");
              std::fflush(stdout);
            }
          }
  for (int k = 0; k < 2; ++k)
    std::printf(
        "all conditions, %-8s n %d/%d  rms %.5f (old %.5f)  max %.4f (old %.4f)  "
        "largest new-old centre difference %.1e px\n",
        k == 0 ? "moments" : "ellipse", total_new[k].n, total_old[k].n, total_new[k].rms(),
        total_old[k].rms(), total_new[k].mx, total_old[k].mx, d_all[k]);
  return 0;
}
