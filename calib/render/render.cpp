#include "calib/render/render.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "calib/core/error.hpp"

namespace spancal {

namespace {

// Undistortion: solve distort(x) = xd for x by Newton with the analytic Jacobian, starting
// from x (a neighbour's solution, so 2-3 steps reach machine precision).
struct Undistorter {
  double k1, k2, p1, p2, k3;
  double fx, fy, cx, cy, skew;

  explicit Undistorter(const CameraIntrinsics& c)
      : k1(c.dist.k1),
        k2(c.dist.k2),
        p1(c.dist.p1),
        p2(c.dist.p2),
        k3(c.dist.k3),
        fx(c.fx),
        fy(c.fy),
        cx(c.cx),
        cy(c.cy),
        skew(c.skew) {}

  void solve(double u, double v, double& x, double& y, int max_steps) const {
    const double yd = (v - cy) / fy;
    const double xd = (u - cx - skew * yd) / fx;
    for (int it = 0; it < max_steps; ++it) {
      const double r2 = x * x + y * y;
      const double rad = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
      const double g = k1 + r2 * (2 * k2 + 3 * k3 * r2);  // d rad / d r2
      const double fxv = x * rad + 2 * p1 * x * y + p2 * (r2 + 2 * x * x) - xd;
      const double fyv = y * rad + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y - yd;
      const double a = rad + 2 * g * x * x + 2 * p1 * y + 6 * p2 * x;
      const double b = 2 * g * x * y + 2 * p1 * x + 2 * p2 * y;
      const double d = rad + 2 * g * y * y + 6 * p1 * y + 2 * p2 * x;
      const double det = a * d - b * b;
      const double sx = (d * fxv - b * fyv) / det;
      const double sy = (a * fyv - b * fxv) / det;
      x -= sx;
      y -= sy;
      if (sx * sx + sy * sy < 1e-30) break;
    }
  }
};

struct PlanePoint {
  double X = 0, Y = 0;
  bool front = false;  // the ray meets the plane in front of the camera
};

// Pixel states after classification.
constexpr int32_t kUniform = -1;       // level known, no supersampling
constexpr int32_t kEdgeNoDisc = -3;    // plate edge or horizon; no disc involved
constexpr int32_t kEdgeAllDiscs = -2;  // test every disc
constexpr int32_t kInsideDisc = -4;    // wholly inside some disc

void validate(const CameraIntrinsics& cam, const PlanarScene& scene, const RenderOptions& o) {
  cam.validate("render: camera");
  auto bad = [](const std::string& m) { throw InputError("render: " + m); };
  if (o.supersample < 1 || o.supersample > 64)
    bad("supersample must be 1..64 (got " + std::to_string(o.supersample) + ")");
  if (o.bit_depth != 8 && o.bit_depth != 16)
    bad("bit_depth must be 8 or 16 (got " + std::to_string(o.bit_depth) + ")");
  if (!(o.blur_sigma_px >= 0) || !(o.noise_sigma >= 0)) bad("blur and noise sigmas must be >= 0");
  if (std::abs(o.gain_x) / 2 + std::abs(o.gain_y) / 2 >= 1)
    bad("illumination gain would reach zero inside the image");
  for (const auto& d : scene.discs) {
    if (std::abs(d.centre_target.z()) > 1e-9) bad("a disc centre is off the plane Z = 0");
    if (!(d.diameter_mm > 0)) bad("a disc has a non-positive diameter");
  }
  if (scene.plate_mm.isEmpty()) bad("the plate outline is empty");
}

// Each disc's image bounding box from 72 rim points (±2 px); a disc whose rim reaches behind the
// camera or far outside the field of view (where the distortion polynomial is no longer a valid
// model) is tested against every pixel.
struct DiscBox {
  int u0, u1, v0, v1;
};
std::vector<DiscBox> discBoxes(const CameraIntrinsics& cam, const Undistorter& und,
                               const Pose& T_cam_target, const PlanarScene& scene) {
  const int W = cam.width, H = cam.height;
  double r2_max = 0;
  for (const auto& [pu, pv] : {std::pair<double, double>{-0.5, -0.5},
                               {W - 0.5, -0.5},
                               {-0.5, H - 0.5},
                               {W - 0.5, H - 0.5}}) {
    double xx = (pu - cam.cx) / cam.fx, yy = (pv - cam.cy) / cam.fy;
    und.solve(pu, pv, xx, yy, 50);
    r2_max = std::max(r2_max, xx * xx + yy * yy);
  }
  std::vector<DiscBox> boxes;
  for (const Disc& disc : scene.discs) {
    const double r = disc.diameter_mm / 2;
    double bu0 = 1e300, bu1 = -1e300, bv0 = 1e300, bv1 = -1e300;
    bool full = false;
    for (int a = 0; a < 72; ++a) {
      const double th = 2 * M_PI * a / 72;
      const Eigen::Vector3d p =
          T_cam_target * (disc.centre_target + r * Eigen::Vector3d(std::cos(th), std::sin(th), 0));
      const double xn = p.x() / p.z(), yn = p.y() / p.z();
      if (p.z() <= 1e-9 || xn * xn + yn * yn > 2.25 * r2_max) {
        full = true;
        break;
      }
      const Eigen::Vector2d px = cam.normalisedToPixel({xn, yn});
      bu0 = std::min(bu0, px.x());
      bu1 = std::max(bu1, px.x());
      bv0 = std::min(bv0, px.y());
      bv1 = std::max(bv1, px.y());
    }
    if (full) {
      boxes.push_back({0, W - 1, 0, H - 1});
    } else if (bu1 < -3 || bv1 < -3 || bu0 > W + 2 || bv0 > H + 2) {
      boxes.push_back({0, -1, 0, -1});  // wholly outside the image
    } else {
      boxes.push_back({std::max(0, static_cast<int>(std::floor(bu0)) - 2),
                       std::min(W - 1, static_cast<int>(std::ceil(bu1)) + 2),
                       std::max(0, static_cast<int>(std::floor(bv0)) - 2),
                       std::min(H - 1, static_cast<int>(std::ceil(bv1)) + 2)});
    }
  }
  return boxes;
}

// What the sensor makes of the radiance `img` (0..1 per pixel): illumination, blur, full scale,
// noise, quantisation.
cv::Mat sensorImage(cv::Mat& img, const RenderOptions& o) {
  const int W = img.cols, H = img.rows;
  if (o.gain_x != 0 || o.gain_y != 0) {
    for (int v = 0; v < H; ++v) {
      float* row = img.ptr<float>(v);
      for (int u = 0; u < W; ++u)
        row[u] *=
            static_cast<float>(1 + o.gain_x * (u - W / 2.0) / W + o.gain_y * (v - H / 2.0) / H);
    }
  }
  cv::Mat out_f;
  if (o.blur_sigma_px > 0)
    cv::GaussianBlur(img, out_f, cv::Size(0, 0), o.blur_sigma_px, o.blur_sigma_px,
                     cv::BORDER_REPLICATE);
  else
    out_f = img.clone();
  const double full_scale = o.bit_depth == 8 ? 255.0 : 65535.0;
  out_f *= full_scale;
  if (o.noise_sigma > 0) {
    cv::Mat noise(H, W, CV_32F);
    cv::RNG rng(o.seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, o.noise_sigma);
    out_f += noise;
  }
  cv::Mat out;
  out_f.convertTo(out, o.bit_depth == 8 ? CV_8U : CV_16U);  // rounds and saturates
  return out;
}

}  // namespace

cv::Mat render(const CameraIntrinsics& cam, const Pose& T_cam_target, const PlanarScene& scene,
               const RenderOptions& o) {
  validate(cam, scene, o);
  const int W = cam.width, H = cam.height;
  const Undistorter und(cam);

  // Plane homography: camera point λ(x, y, 1) = G (X, Y, 1), G = [r1 r2 t]; its inverse maps
  // normalised coordinates to the plane, and the sign of the third component says whether
  // the intersection lies in front of the camera.
  Eigen::Matrix3d G;
  G.col(0) = T_cam_target.linear().col(0);
  G.col(1) = T_cam_target.linear().col(1);
  G.col(2) = T_cam_target.translation();
  if (std::abs(G.determinant()) < 1e-12 * G.norm())
    throw InputError("render: the camera lies in the target plane (edge-on view)");
  const Eigen::Matrix3d Gi = G.inverse();
  auto toPlane = [&Gi](double x, double y) {
    const Eigen::Vector3d h = Gi * Eigen::Vector3d(x, y, 1);
    PlanePoint p;
    p.front = h.z() > 0;
    p.X = h.x() / h.z();
    p.Y = h.y() / h.z();
    return p;
  };

  const std::vector<DiscBox> boxes = discBoxes(cam, und, T_cam_target, scene);

  // Row by row: corners of rows v and v+1 (normalised coordinates and plane points), then
  // classification of each pixel by its plane footprint (centre and enclosing radius), then
  // the discs whose box covers the row, then supersampling of the edge pixels.
  const int CW = W + 1;
  std::vector<double> nx0(CW), ny0(CW), nx1(CW), ny1(CW);
  std::vector<PlanePoint> pc0(CW), pc1(CW);
  std::vector<int32_t> state(W);
  std::vector<double> fcx(W), fcy(W), frho(W);
  cv::Mat img(H, W, CV_32F);
  auto cornerRow = [&](int j, std::vector<double>& nxr, std::vector<double>& nyr,
                       std::vector<PlanePoint>& pcr, bool warm) {
    double xx = (-0.5 - cam.cx) / cam.fx, yy = (j - 0.5 - cam.cy) / cam.fy;
    for (int i = 0; i < CW; ++i) {
      if (warm) {  // start from the corner above
        xx = nxr[i];
        yy = nyr[i];
      }
      und.solve(i - 0.5, j - 0.5, xx, yy, 30);
      nxr[i] = xx;
      nyr[i] = yy;
      pcr[i] = toPlane(xx, yy);
    }
  };
  cornerRow(0, nx0, ny0, pc0, false);
  nx1 = nx0;
  ny1 = ny0;
  const auto& box = scene.plate_mm;
  const int S = o.supersample;
  const double inv_s = 1.0 / S;
  for (int v = 0; v < H; ++v) {
    cornerRow(v + 1, nx1, ny1, pc1, true);
    float* level = img.ptr<float>(v);
    for (int u = 0; u < W; ++u) {
      level[u] = static_cast<float>(scene.background_level);
      state[u] = kUniform;
      const PlanePoint* q[4] = {&pc0[u], &pc0[u + 1], &pc1[u], &pc1[u + 1]};
      const int n_front = q[0]->front + q[1]->front + q[2]->front + q[3]->front;
      frho[u] = -1;
      if (n_front == 0) continue;  // the plane lies behind the camera over this whole pixel
      if (n_front < 4) {           // the horizon crosses the pixel
        state[u] = kEdgeAllDiscs;
        continue;
      }
      const double mx = 0.25 * (q[0]->X + q[1]->X + q[2]->X + q[3]->X);
      const double my = 0.25 * (q[0]->Y + q[1]->Y + q[2]->Y + q[3]->Y);
      double rho2 = 0;
      for (const auto* p : q)
        rho2 = std::max(rho2, (p->X - mx) * (p->X - mx) + (p->Y - my) * (p->Y - my));
      // 2 % margin covers the slight bending of the footprint's sides by the distortion.
      const double rho = 1.02 * std::sqrt(rho2) + 1e-12;
      fcx[u] = mx;
      fcy[u] = my;
      frho[u] = rho;
      const double din = std::min(std::min(mx - box.min().x(), box.max().x() - mx),
                                  std::min(my - box.min().y(), box.max().y() - my));
      const double ex = std::max({box.min().x() - mx, mx - box.max().x(), 0.0});
      const double ey = std::max({box.min().y() - my, my - box.max().y(), 0.0});
      if (din > rho)
        level[u] = static_cast<float>(scene.plate_level);
      else if (ex * ex + ey * ey <= rho * rho)
        state[u] = kEdgeNoDisc;
    }
    for (size_t d = 0; d < scene.discs.size(); ++d) {
      const DiscBox& b = boxes[d];
      if (v < b.v0 || v > b.v1) continue;
      const Disc& disc = scene.discs[d];
      const double r = disc.diameter_mm / 2;
      const double dcx = disc.centre_target.x(), dcy = disc.centre_target.y();
      for (int u = b.u0; u <= b.u1; ++u) {
        if (frho[u] < 0) continue;  // behind the camera, or horizon (tests everything)
        const double ex = fcx[u] - dcx, ey = fcy[u] - dcy;
        const double dist2 = ex * ex + ey * ey;
        const double out = r + frho[u];
        if (dist2 > out * out) continue;
        const double in = r - frho[u];
        if (in > 0 && dist2 < in * in) {
          level[u] = static_cast<float>(scene.disc_level);
          state[u] = state[u] >= 0 ? kEdgeAllDiscs : kInsideDisc;
        } else if (state[u] == kUniform || state[u] == kEdgeNoDisc) {
          state[u] = static_cast<int32_t>(d);
        } else if (state[u] != static_cast<int32_t>(d)) {
          state[u] = kEdgeAllDiscs;
        }
      }
    }
    for (int u = 0; u < W; ++u) {
      const int32_t st = state[u];
      if (st == kUniform || st == kInsideDisc) continue;
      double sum = 0;
      for (int b = 0; b < S; ++b) {
        const double fb = (b + 0.5) * inv_s;
        for (int a = 0; a < S; ++a) {
          const double fa = (a + 0.5) * inv_s;
          // Bilinear start between the corners, then Newton to the exact inverse.
          double sx = (1 - fb) * ((1 - fa) * nx0[u] + fa * nx0[u + 1]) +
                      fb * ((1 - fa) * nx1[u] + fa * nx1[u + 1]);
          double sy = (1 - fb) * ((1 - fa) * ny0[u] + fa * ny0[u + 1]) +
                      fb * ((1 - fa) * ny1[u] + fa * ny1[u + 1]);
          und.solve(u - 0.5 + fa, v - 0.5 + fb, sx, sy, 3);
          const PlanePoint p = toPlane(sx, sy);
          double lv = scene.background_level;
          if (p.front && box.contains(Eigen::Vector2d(p.X, p.Y))) {
            lv = scene.plate_level;
            auto inside = [&](const Disc& dd) {
              const double ex = p.X - dd.centre_target.x(), ey = p.Y - dd.centre_target.y();
              return ex * ex + ey * ey < 0.25 * dd.diameter_mm * dd.diameter_mm;
            };
            if (st >= 0) {
              if (inside(scene.discs[static_cast<size_t>(st)])) lv = scene.disc_level;
            } else if (st == kEdgeAllDiscs) {
              for (const auto& dd : scene.discs)
                if (inside(dd)) {
                  lv = scene.disc_level;
                  break;
                }
            }
          }
          sum += lv;
        }
      }
      level[u] = static_cast<float>(sum * inv_s * inv_s);
    }
    std::swap(nx0, nx1);
    std::swap(ny0, ny1);
    std::swap(pc0, pc1);
  }

  return sensorImage(img, o);
}

}  // namespace spancal
