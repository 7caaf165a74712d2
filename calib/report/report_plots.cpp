#include "calib/report/report_plots.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "calib/report/svg.hpp"

namespace spancal::report {

namespace {

// A round number near v (1, 2 or 5 × 10^k).
double roundNice(double v) {
  if (!(v > 0) || !std::isfinite(v)) return 1;
  const double mag = std::pow(10.0, std::floor(std::log10(v)));
  for (const double m : {1.0, 2.0, 5.0})
    if (m * mag >= v * 0.75) return m * mag;
  return 10 * mag;
}

// The smallest round number (1, 1.5, 2, 2.5, 3, 4, 5, 6, 8 × 10^k) not below v: an axis limit that
// keeps every point inside.
double ceilNice(double v) {
  if (!(v > 0) || !std::isfinite(v)) return 1;
  const double mag = std::pow(10.0, std::floor(std::log10(v)));
  for (const double m : {1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0})
    if (m * mag >= v) return m * mag;
  return 10 * mag;
}

void noData(Svg& s, const std::string& what) {
  s.text(s.width() / 2, s.height() / 2, what, 12, Svg::Anchor::Middle, "#999");
}

// The image frame scaled into the SVG: returns px per image pixel.
double frameScale(const CameraSection& c, double max_w, double max_h) {
  const double W = std::max(c.intrinsics.width, 1), H = std::max(c.intrinsics.height, 1);
  return std::min(max_w / W, max_h / H);
}

}  // namespace

std::string residualScatterSvg(const CameraSection& c) {
  Svg s(340, 320, "scatter-" + c.name);
  double lim = 0;
  for (const auto& p : c.residuals) lim = std::max(lim, p.residual_px.cwiseAbs().maxCoeff());
  lim = ceilNice(std::max(lim, 1e-3) * 1.05);
  Axes ax(s, 58, 28, 260, 250, {-lim, lim}, {-lim, lim}, false, true);
  ax.draw("du (px)", "dv (px, down)", "Residuals " + c.name + " (predicted − observed)");
  if (c.residuals.empty()) {
    noData(s, "no residuals");
    return s.str();
  }
  const auto o = ax.map(0, 0);
  s.line(o.x(), ax.map(0, -lim).y(), o.x(), ax.map(0, lim).y(), {"#aaa", 1, {}});
  s.line(ax.map(-lim, 0).x(), o.y(), ax.map(lim, 0).x(), o.y(), {"#aaa", 1, {}});
  for (const auto& p : c.residuals) {
    const auto q = ax.map(p.residual_px.x(), p.residual_px.y());
    s.circle(q.x(), q.y(), 1.8, paletteColour(p.placement), {"none", 0, {}}, 0.7);
  }
  s.circle(o.x(), o.y(), c.rms_px * ax.scaleX(), "none", {"#000", 1.2, "4 3"});
  s.text(318, 42, "rms " + num(c.rms_px, 3) + " px (dashed)", 10, Svg::Anchor::End);
  s.text(318, 55, std::to_string(c.residuals.size()) + " points, colour = placement", 10,
         Svg::Anchor::End, "#555");
  return s.str();
}

std::string residualHistogramSvg(const CameraSection& c) {
  Svg s(340, 320, "histogram-" + c.name);
  double mx = std::max(c.max_px, 1e-3);
  const double top = ceilNice(mx * 1.05);
  const int bins = 20;
  std::vector<int> h(bins, 0);
  for (const auto& p : c.residuals)
    ++h[static_cast<size_t>(std::clamp(int(p.residual_px.norm() / top * bins), 0, bins - 1))];
  const int hmax = std::max(1, *std::max_element(h.begin(), h.end()));
  Axes ax(s, 58, 28, 260, 250, {0, top}, {0, double(hmax) * 1.1});
  ax.draw("|residual| (px)", "points", "Residual lengths " + c.name);
  if (c.residuals.empty()) {
    noData(s, "no residuals");
    return s.str();
  }
  for (int b = 0; b < bins; ++b) {
    const auto a = ax.map(top * b / bins, h[static_cast<size_t>(b)]);
    const auto z = ax.map(top * (b + 1) / bins, 0);
    s.rect(a.x() + 0.5, a.y(), z.x() - a.x() - 1, z.y() - a.y(), "#4a7fb5");
  }
  const auto rm = ax.map(c.rms_px, 0);
  s.line(rm.x(), 28, rm.x(), rm.y(), {"#d62728", 1.5, "5 3"});
  s.text(rm.x() + 4, 40, "rms " + num(c.rms_px, 3) + " px", 10, Svg::Anchor::Start, "#d62728");
  s.text(318, 54, "max " + num(c.max_px, 3) + " px", 10, Svg::Anchor::End);
  return s.str();
}

std::string residualVectorSvg(const CameraSection& c) {
  const double k = frameScale(c, 480, 380);
  const double W = c.intrinsics.width * k, H = c.intrinsics.height * k;
  Svg s(W + 70, H + 80, "vectors-" + c.name);
  const double x0 = 50, y0 = 28;
  Axes ax(s, x0, y0, W, H, {-0.5, c.intrinsics.width - 0.5}, {-0.5, c.intrinsics.height - 0.5},
          false);
  if (!c.image_png.empty()) s.pngImage(x0, y0, W, H, c.image_png, 0.55);
  ax.draw("u (px)", "v (px)", "Residual vectors over the image, " + c.name);
  double rms = std::max(c.rms_px, 1e-6);
  // Exaggerate so that an rms-sized residual is ~4 % of the frame width.
  const double gain = roundNice(0.04 * c.intrinsics.width / rms);
  for (const auto& p : c.residuals) {
    const auto a = ax.map(p.observed_px.x(), p.observed_px.y());
    const Eigen::Vector2d tip = p.observed_px + gain * p.residual_px;
    const auto b = ax.map(tip.x(), tip.y());
    s.circle(a.x(), a.y(), 1.2, "#0b3d91");
    s.arrow(a.x(), a.y(), b.x(), b.y(), {"#d62728", 1, {}}, 3.5);
  }
  // Scale: an arrow for a round residual length.
  const double ref = roundNice(rms);
  const double len = ref * gain * ax.scaleX();
  const double sy = y0 + H + 48;
  s.arrow(x0, sy, x0 + len, sy, {"#d62728", 1.5, {}}, 4);
  s.text(x0 + len + 6, sy + 4,
         "= " + num(ref, ref < 0.1 ? 3 : 2) + " px residual (arrows × " + num(gain, 0) + ")", 10);
  if (c.image_placement >= 0)
    s.text(x0 + W, sy + 4,
           "image: placement " + std::to_string(c.image_placement + 1) + "; arrows: all placements",
           10, Svg::Anchor::End, "#555");
  return s.str();
}

std::string coverageSvg(const CameraSection& c) {
  const double k = frameScale(c, 360, 290);
  const double W = c.intrinsics.width * k, H = c.intrinsics.height * k;
  Svg s(W + 70, H + 100, "coverage-" + c.name);
  const double x0 = 50, y0 = 28;
  Axes ax(s, x0, y0, W, H, {-0.5, c.intrinsics.width - 0.5}, {-0.5, c.intrinsics.height - 0.5},
          false);
  const auto& cov = c.coverage;
  const int g = std::max(cov.grid, 1);
  for (int cell = 0; cell < g * g && cell < int(cov.counts.size()); ++cell) {
    const double cx = x0 + (cell % g) * W / g, cy = y0 + (cell / g) * H / g;
    if (cov.counts[static_cast<size_t>(cell)] == 0)
      s.rect(cx, cy, W / g, H / g, "#d62728", {"none", 0, {}}, 0.15);
  }
  ax.draw("u (px)", "v (px)", "Coverage " + c.name + " (points per cell)");
  for (int i = 1; i < g; ++i) {
    s.line(x0 + i * W / g, y0, x0 + i * W / g, y0 + H, {"#555", 1, "3 3"});
    s.line(x0, y0 + i * H / g, x0 + W, y0 + i * H / g, {"#555", 1, "3 3"});
  }
  for (const auto& p : c.residuals) {
    const auto q = ax.map(p.observed_px.x(), p.observed_px.y());
    s.circle(q.x(), q.y(), 1.6, paletteColour(p.placement), {"none", 0, {}}, 0.8);
  }
  for (int cell = 0; cell < g * g && cell < int(cov.counts.size()); ++cell) {
    const double cx = x0 + (cell % g + 0.5) * W / g, cy = y0 + (cell / g + 0.5) * H / g;
    s.text(cx, cy + 5, std::to_string(cov.counts[static_cast<size_t>(cell)]), 14,
           Svg::Anchor::Middle, "#111", 0, true);
  }
  s.text(x0, y0 + H + 62,
         std::to_string(cov.empty_cells.size()) + " empty cells (shaded); attitude spread " +
             num(cov.attitude_spread_deg, 1) + "°",
         10, Svg::Anchor::Start, "#333");
  return s.str();
}

std::string placementSvg(const CalibrationReport& r) {
  const int n = std::max<int>(1, static_cast<int>(r.placements.size()));
  const int ncam = std::max<int>(1, static_cast<int>(r.cameras.size()));
  const double w = std::clamp(60.0 + n * (14.0 * ncam + 22), 480.0, 1100.0);
  Svg s(w, 300, "placements");
  double top = 0;
  for (const auto& p : r.placements) {
    top = std::max(top, p.loo_checked ? p.loo_rms_px : 0.0);
    for (const auto& v : p.views) top = std::max(top, v.rms_px);
  }
  top = ceilNice(std::max(top, 1e-3) * 1.1);
  const double L = 58, T = 30, PW = w - L - 130, PH = 210;
  Axes ax(s, L, T, PW, PH, {0, double(n)}, {0, top});
  // No x ticks: placements are categories.
  for (const double v : niceTicks(0, top, 5)) {
    const auto q = ax.map(0, v);
    s.line(L, q.y(), L + PW, q.y(), {"#e3e3e3", 1, {}});
    s.text(L - 4, q.y() + 3.5, num(v, v < 0.1 ? 3 : 2), 10, Svg::Anchor::End, "#444");
  }
  s.rect(L, T, PW, PH, "none", {"#777", 1, {}});
  s.text(L, T - 10, "Fitted rms per camera and leave-one-out prediction rms", 12,
         Svg::Anchor::Start, "#111", 0, true);
  s.text(L - 40, T + PH / 2, "rms (px)", 11, Svg::Anchor::Middle, "#222", -90);
  const double slot = PW / n;
  const double bw = std::min(14.0, 0.8 * slot / (ncam + 1));
  for (int i = 0; i < static_cast<int>(r.placements.size()); ++i) {
    const auto& p = r.placements[static_cast<size_t>(i)];
    const double x = L + i * slot + 0.5 * (slot - bw * (ncam + 1));
    for (int k = 0; k < ncam; ++k) {
      const std::string& cam = r.cameras[static_cast<size_t>(k)].name;
      for (const auto& v : p.views) {
        if (v.camera != cam) continue;
        if (!v.used) {
          s.text(x + (k + 0.5) * bw, T + PH - 4, "×", 12, Svg::Anchor::Middle, "#d62728", 0, true);
          continue;
        }
        const auto q = ax.map(0, v.rms_px);
        s.rect(x + k * bw, q.y(), bw - 1, T + PH - q.y(), paletteColour(k));
      }
    }
    if (p.loo_checked) {
      const auto q = ax.map(0, p.loo_rms_px);
      s.rect(x + ncam * bw, q.y(), bw - 1, T + PH - q.y(), "#333", {"none", 0, {}}, 0.85);
    }
    s.text(L + (i + 0.5) * slot, T + PH + 14, std::to_string(p.placement + 1), 10,
           Svg::Anchor::Middle);
  }
  s.text(L + PW / 2, T + PH + 32, "placement (× = view refused)", 11, Svg::Anchor::Middle);
  double ly = T + 8;
  for (int k = 0; k < ncam; ++k, ly += 16) {
    s.rect(L + PW + 12, ly, 10, 10, paletteColour(k));
    s.text(L + PW + 27, ly + 9, r.cameras[static_cast<size_t>(k)].name + " fitted", 10);
  }
  s.rect(L + PW + 12, ly, 10, 10, "#333");
  s.text(L + PW + 27, ly + 9, "leave-one-out", 10);
  return s.str();
}

std::string rigSvg(const CalibrationReport& r, RigView view) {
  const bool top = view == RigView::Top;
  Svg s(520, 410, top ? "rig-top" : "rig-side");
  // Plane coordinates: top (x, z), side (z, y).
  auto plane = [&](const Eigen::Vector3d& p) {
    return top ? Eigen::Vector2d(p.x(), p.z()) : Eigen::Vector2d(p.z(), p.y());
  };
  // Working distance: median camera-to-target distance (1 m without targets).
  std::vector<double> dist;
  for (const auto& t : r.targets) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (const auto& q : t.points_base) m += q;
    m /= double(std::max<size_t>(1, t.points_base.size()));
    double best = 1e18;
    for (const auto& c : r.cameras)
      best = std::min(best, (m - c.extrinsics.T_base_cam.translation()).norm());
    dist.push_back(best);
  }
  std::sort(dist.begin(), dist.end());
  const double D = dist.empty() ? 1000.0 : 1.15 * dist[dist.size() / 2];
  struct Fov {
    Eigen::Vector2d c, a, b, axis;
  };
  std::vector<Fov> fovs;
  std::vector<Eigen::Vector2d> all;
  for (const auto& c : r.cameras) {
    const Pose& T = c.extrinsics.T_base_cam;
    const auto& K = c.intrinsics;
    auto ray = [&](double u, double v) {
      const Eigen::Vector2d xn = K.pixelToNormalised({u, v});
      return Eigen::Vector3d(T * (D * Eigen::Vector3d(xn.x(), xn.y(), 1)));
    };
    Fov f;
    f.c = plane(T.translation());
    f.a = top ? plane(ray(-0.5, K.cy)) : plane(ray(K.cx, -0.5));
    f.b = top ? plane(ray(K.width - 0.5, K.cy)) : plane(ray(K.cx, K.height - 0.5));
    f.axis = plane(ray(K.cx, K.cy));
    fovs.push_back(f);
    all.insert(all.end(), {f.c, f.a, f.b});
  }
  for (const auto& t : r.targets)
    for (const auto& q : t.points_base) all.push_back(plane(q));
  Range xr{1e18, -1e18}, yr{1e18, -1e18};
  for (const auto& p : all) {
    xr = {std::min(xr.lo, p.x()), std::max(xr.hi, p.x())};
    yr = {std::min(yr.lo, p.y()), std::max(yr.hi, p.y())};
  }
  const double pad = 0.08 * std::max(xr.hi - xr.lo, yr.hi - yr.lo) + 50;
  xr = {xr.lo - pad, xr.hi + pad};
  yr = {yr.lo - pad, yr.hi + pad};
  // Top: z (forward) up the page; side: y (down) down the page.
  Axes ax(s, 70, 30, 420, 310, xr, yr, top, true);
  ax.draw(top ? "x (mm, base frame)" : "z (mm, forward)", top ? "z (mm, forward)" : "y (mm, down)",
          top ? "Rig from above (base frame)" : "Rig from the side (base frame)", 0);
  for (const auto& t : r.targets) {
    std::vector<Eigen::Vector2d> pts;
    for (const auto& q : t.points_base) {
      const Eigen::Vector2d p = plane(q);
      pts.push_back(ax.map(p.x(), p.y()));
    }
    s.polyline(pts, {paletteColour(t.placement), 1.5, {}}, t.closed, paletteColour(t.placement),
               t.closed ? 0.35 : 0.9);
  }
  std::vector<Eigen::Vector3d> labels;  // x, baseline y, width of each label placed
  for (size_t k = 0; k < fovs.size(); ++k) {
    const auto& f = fovs[k];
    const auto c = ax.map(f.c.x(), f.c.y()), a = ax.map(f.a.x(), f.a.y()),
               b = ax.map(f.b.x(), f.b.y()), m = ax.map(f.axis.x(), f.axis.y());
    s.polyline({c, a, b}, {"#555", 1, {}}, true, "#999", 0.25);
    s.line(c.x(), c.y(), m.x(), m.y(), {"#555", 1, "4 3"});
    // Numbered markers: the legend below resolves cameras drawn close together.
    s.rect(c.x() - 6, c.y() - 6, 12, 12, r.cameras[k].base ? "#000" : "#1f77b4");
    s.text(c.x(), c.y() + 3.5, std::to_string(k + 1), 9, Svg::Anchor::Middle, "#fff", 0, true);
    // Cameras can sit close together in one view: the first label position (below, above,
    // further out) that overlaps no label placed before.
    const std::string label = r.cameras[k].name + (r.cameras[k].base ? " (base)" : "");
    const double lw = 7.0 * double(label.size()), lh = 12;
    double ly = c.y() + 16;
    for (const double dy : {16.0, -8.0, 29.0, -21.0, 42.0, -34.0, 55.0}) {
      const double y = c.y() + dy;
      bool free = true;
      for (const auto& q : labels)
        free = free && (c.x() + 8 + lw < q.x() || q.x() + q.z() < c.x() + 8 || y < q.y() - lh ||
                        y - lh > q.y());
      if (free) {
        ly = y;
        break;
      }
    }
    labels.push_back({c.x() + 8, ly, lw});
    if (ly != c.y() + 16)  // moved away from its marker: a leader line says whose it is
      s.line(c.x() + 5, c.y(), c.x() + 10, ly - 4, {"#000", 0.8, {}});
    s.text(c.x() + 12, ly, label, 11, Svg::Anchor::Start, "#000", 0, true);
  }
  std::string legend;
  for (size_t k = 0; k < r.cameras.size(); ++k)
    legend += (legend.empty() ? "" : ", ") + std::to_string(k + 1) + " = " + r.cameras[k].name;
  s.text(70, 388, "cameras: " + legend, 10, Svg::Anchor::Start, "#000");
  s.text(70, 402,
         "field of view to " + num(D, 0) +
             " mm (shaded), targets: " + std::to_string(r.targets.size()) + " (colour = placement)",
         10, Svg::Anchor::Start, "#444");
  return s.str();
}

}  // namespace spancal::report
