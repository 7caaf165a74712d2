// Accuracy of the disc-centroid model (calib/geometry/disc_projection.hpp) against a dense
// shoelace reference, and the size of the perspective bias it models.
#include <gtest/gtest.h>

#include <ceres/jet.h>
#include <ceres/rotation.h>

#include <cmath>
#include <random>

#include "calib/core/pose.hpp"
#include "calib/geometry/disc_projection.hpp"
#include "calib/rod/rod_simulation.hpp"

namespace spancal {
namespace {

// Shoelace area centroid of the polygon of n rim points.
Eigen::Vector2d denseCentroid(const CameraIntrinsics& cam, const Pose& T_cam_target,
                              const Eigen::Vector2d& c, double diameter, int n) {
  const double r = 0.5 * diameter;
  const Eigen::Vector2d c0 = cam.project(T_cam_target * Eigen::Vector3d(c.x(), c.y(), 0));
  double A = 0, mx = 0, my = 0;
  Eigen::Vector2d prev;
  for (int k = 0; k <= n; ++k) {
    const double th = 2 * M_PI * k / n;
    const Eigen::Vector3d p(c.x() + r * std::cos(th), c.y() + r * std::sin(th), 0);
    const Eigen::Vector2d q = cam.project(T_cam_target * p) - c0;
    if (k > 0) {
      const double cr = prev.x() * q.y() - q.x() * prev.y();
      A += cr;
      mx += (prev.x() + q.x()) * cr;
      my += (prev.y() + q.y()) * cr;
    }
    prev = q;
  }
  return c0 + Eigen::Vector2d(mx, my) / (3 * A);
}

Eigen::Vector2d modelCentroid(const CameraIntrinsics& cam, const Pose& T, const Eigen::Vector2d& c,
                              double diameter, int K) {
  const auto lin = cam.linearArray();
  const auto dist = cam.dist.asArray();
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = T.rotation();
  const Eigen::Vector3d t = T.translation();
  Eigen::Vector2d out;
  discImageCentroid(lin.data(), dist.data(), R.data(), t.data(), c.x(), c.y(), diameter, out.data(),
                    K);
  return out;
}

struct Case {
  Pose T;
  Eigen::Vector2d centre;
  double diameter;
};

// Random disc placements on the paper's rig: target 740-850 mm away, tilted up to 50°, the
// disc anywhere that projects inside the image.
std::vector<Case> randomCases(int n, unsigned seed) {
  const CameraIntrinsics cam = paperIntrinsics(0);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1, 1);
  const double diams[] = {15, 30, 60};
  std::vector<Case> out;
  while (static_cast<int>(out.size()) < n) {
    Eigen::Vector3d axis(U(rng), U(rng), 0.3 * U(rng));
    axis.normalize();
    const double tilt = (0.5 + 0.5 * U(rng)) * 50.0 * M_PI / 180.0;
    const Pose T =
        makePose(axis * tilt, Eigen::Vector3d(100 * U(rng), 100 * U(rng), 795 + 55 * U(rng)));
    const Eigen::Vector2d c(180 * U(rng), 180 * U(rng));
    const Eigen::Vector3d pc = T * Eigen::Vector3d(c.x(), c.y(), 0);
    if (!cam.inImage(cam.project(pc), 40)) continue;
    out.push_back({T, c, diams[out.size() % 3]});
  }
  return out;
}

TEST(DiscProjection, ConvergesToDenseReference) {
  const CameraIntrinsics cam = paperIntrinsics(0);
  const auto cases = randomCases(60, 7);
  double max_err[4] = {0, 0, 0, 0};
  const int Ks[4] = {8, 16, 24, 32};
  double max_poly48 = 0;
  for (const auto& cs : cases) {
    const Eigen::Vector2d ref = denseCentroid(cam, cs.T, cs.centre, cs.diameter, 200000);
    for (int i = 0; i < 4; ++i)
      max_err[i] = std::max(max_err[i],
                            (modelCentroid(cam, cs.T, cs.centre, cs.diameter, Ks[i]) - ref).norm());
    max_poly48 =
        std::max(max_poly48, (denseCentroid(cam, cs.T, cs.centre, cs.diameter, 48) - ref).norm());
  }
  std::printf(
      "max error vs dense: K=8 %.2e, K=16 %.2e, K=24 %.2e, K=32 %.2e px; "
      "48-gon shoelace %.2e px\n",
      max_err[0], max_err[1], max_err[2], max_err[3], max_poly48);
  EXPECT_LT(max_err[0], 1e-5);
  EXPECT_LT(max_err[1], 1e-8);  // the default, kDefaultRimSamples
  EXPECT_LT(max_err[3], 1e-8);
  EXPECT_GT(max_poly48, 1e-4);  // the shoelace polygon is far worse at equal cost
}

TEST(DiscProjection, BiasIsLargeOnPaperRig) {
  // The modelled effect is real: centroid minus projected centre, over the cases above.
  const CameraIntrinsics cam = paperIntrinsics(0);
  const auto cases = randomCases(300, 11);
  double ss = 0, max60 = 0;
  for (const auto& cs : cases) {
    const Eigen::Vector2d proj =
        cam.project(cs.T * Eigen::Vector3d(cs.centre.x(), cs.centre.y(), 0));
    const double b =
        (modelCentroid(cam, cs.T, cs.centre, cs.diameter, kDefaultRimSamples) - proj).norm();
    ss += b * b;
    if (cs.diameter == 60) max60 = std::max(max60, b);
  }
  const double rms = std::sqrt(ss / cases.size());
  std::printf("bias centroid-vs-projected-centre: RMS %.3f px, max (Ø60) %.3f px\n", rms, max60);
  EXPECT_GT(rms, 0.05);
  EXPECT_GT(max60, 0.3);
}

TEST(DiscProjection, ZeroDiameterIsProjectedCentreAndJetsWork) {
  const CameraIntrinsics cam = paperIntrinsics(0);
  const auto cs = randomCases(1, 3).front();
  // A tiny disc has its centroid at the projected centre (bias ~ diameter²).
  const Eigen::Vector2d proj = cam.project(cs.T * Eigen::Vector3d(cs.centre.x(), cs.centre.y(), 0));
  EXPECT_LT((modelCentroid(cam, cs.T, cs.centre, 0.01, 24) - proj).norm(), 1e-7);

  // Derivative w.r.t. the diameter through Jets matches a central difference.
  using J = ceres::Jet<double, 1>;
  const auto lin = cam.linearArray();
  const auto dist = cam.dist.asArray();
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> Rd = cs.T.rotation();
  J R[9], t[3], lj[5], dj[5];
  for (int i = 0; i < 9; ++i) R[i] = J(Rd.data()[i]);
  for (int i = 0; i < 3; ++i) t[i] = J(cs.T.translation()[i]);
  for (int i = 0; i < 5; ++i) lj[i] = J(lin[static_cast<size_t>(i)]);
  for (int i = 0; i < 5; ++i) dj[i] = J(dist[static_cast<size_t>(i)]);
  J out[2];
  discImageCentroid(lj, dj, R, t, J(cs.centre.x()), J(cs.centre.y()), J(30.0, 0), out);
  const double h = 1e-4;
  const Eigen::Vector2d fd = (modelCentroid(cam, cs.T, cs.centre, 30 + h, 24) -
                              modelCentroid(cam, cs.T, cs.centre, 30 - h, 24)) /
                             (2 * h);
  EXPECT_NEAR(out[0].v[0], fd.x(), 1e-6);
  EXPECT_NEAR(out[1].v[0], fd.y(), 1e-6);
  EXPECT_NEAR(out[0].a, modelCentroid(cam, cs.T, cs.centre, 30, 24).x(), 1e-12);
}

}  // namespace
}  // namespace spancal
