// Centre-estimator study (issue 2): GreyMoments vs EdgeEllipse against the exact area centroid
// of each imaged disc, on rendered frames of method R's rig. Prints one table row per
// condition: bias (mean error vector length), RMS and max error, and the detector's predicted
// 1σ. Conditions: noise 0.5 / 1 / 3 grey levels (8-bit scale), blur 0.5 / 1 / 1.5 px, 8 and
// 16 bit, tilt 17° / 46°, gain 0.65-1.35 across the image, both polarities, `--seeds` frames each.
#include <opencv2/core.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "calib/detect/blob.hpp"
#include "calib/render/disc_image.hpp"
#include "calib/render/render.hpp"
#include "tests/calib/render/rig.hpp"

using namespace spancal;

int main(int argc, char** argv) {
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 2;
  cv::setNumThreads(1);
  const CameraIntrinsics cam = testrig::referenceCamera();
  std::printf("%-5s %5s %3s %5s %4s %-8s %6s %8s %8s %8s %8s\n", "pol", "tilt", "bit", "noise",
              "blur", "method", "n", "bias", "rms", "max", "pred");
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
              double sx = 0, sy = 0, s2 = 0, mx = 0, p2 = 0;
              int n = 0;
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
                for (const auto& c : tg.circles()) {
                  const DiscImage gt = imageOfDisc(cam, T, {c.centre_target, c.diameter_mm});
                  const Blob* best = nullptr;
                  double bd = 2;
                  for (const auto& b : blobs)
                    if ((b.centre_px - gt.centroid_px).norm() < bd) {
                      bd = (b.centre_px - gt.centroid_px).norm();
                      best = &b;
                    }
                  if (!best) continue;
                  const Eigen::Vector2d e = best->centre_px - gt.centroid_px;
                  sx += e.x();
                  sy += e.y();
                  s2 += e.squaredNorm();
                  mx = std::max(mx, e.norm());
                  p2 += 2 * best->centre_sigma_px * best->centre_sigma_px;
                  ++n;
                }
              }
              std::printf("%-5s %5.0f %3d %5.1f %4.1f %-8s %6d %8.4f %8.4f %8.4f %8.4f\n",
                          pol == Polarity::WhiteOnBlack ? "WoB" : "BoW", tilt * 180 / M_PI, bits,
                          noise, blur, m == CentreMethod::GreyMoments ? "moments" : "ellipse", n,
                          std::hypot(sx / n, sy / n), std::sqrt(s2 / n), mx, std::sqrt(p2 / n));
              std::fflush(stdout);
            }
          }
  return 0;
}
