#include "calib/report/svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace spancal::report {

std::string xmlEscape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string num(double v, int decimals) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s.size() > 1 && s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos)
    s.erase(0, 1);  // "-0.00" -> "0.00"
  return s;
}

namespace {
std::string strokeAttrs(const Stroke& s) {
  std::string a =
      " stroke=\"" + xmlEscape(s.colour) + "\" stroke-width=\"" + num(s.width, 2) + "\"";
  if (!s.dash.empty()) a += " stroke-dasharray=\"" + xmlEscape(s.dash) + "\"";
  return a;
}
std::string opacityAttr(double o) {
  return o < 1 ? " opacity=\"" + num(o, 2) + "\"" : std::string();
}
}  // namespace

Svg::Svg(double width, double height, std::string id)
    : width_(width), height_(height), id_(std::move(id)) {}

void Svg::line(double x1, double y1, double x2, double y2, const Stroke& s) {
  body_ += "<line x1=\"" + num(x1) + "\" y1=\"" + num(y1) + "\" x2=\"" + num(x2) + "\" y2=\"" +
           num(y2) + "\"" + strokeAttrs(s) + "/>";
}

void Svg::rect(double x, double y, double w, double h, const std::string& fill, const Stroke& s,
               double opacity) {
  body_ += "<rect x=\"" + num(x) + "\" y=\"" + num(y) + "\" width=\"" + num(std::max(w, 0.0)) +
           "\" height=\"" + num(std::max(h, 0.0)) + "\" fill=\"" + xmlEscape(fill) + "\"" +
           strokeAttrs(s) + opacityAttr(opacity) + "/>";
}

void Svg::circle(double cx, double cy, double r, const std::string& fill, const Stroke& s,
                 double opacity) {
  body_ += "<circle cx=\"" + num(cx) + "\" cy=\"" + num(cy) + "\" r=\"" + num(r) + "\" fill=\"" +
           xmlEscape(fill) + "\"" + strokeAttrs(s) + opacityAttr(opacity) + "/>";
}

void Svg::polyline(const std::vector<Eigen::Vector2d>& pts, const Stroke& s, bool closed,
                   const std::string& fill, double opacity) {
  std::string p;
  for (const auto& q : pts) p += num(q.x()) + "," + num(q.y()) + " ";
  if (!p.empty()) p.pop_back();
  body_ += std::string(closed ? "<polygon" : "<polyline") + " points=\"" + p + "\" fill=\"" +
           xmlEscape(fill) + "\"" + strokeAttrs(s) + opacityAttr(opacity) + "/>";
}

void Svg::arrow(double x1, double y1, double x2, double y2, const Stroke& s, double head) {
  line(x1, y1, x2, y2, s);
  const double dx = x2 - x1, dy = y2 - y1, len = std::hypot(dx, dy);
  if (len < 1e-9) return;
  const double ux = dx / len, uy = dy / len, h = std::min(head, 0.6 * len);
  polyline({{x2 - h * ux + 0.5 * h * uy, y2 - h * uy - 0.5 * h * ux},
            {x2, y2},
            {x2 - h * ux - 0.5 * h * uy, y2 - h * uy + 0.5 * h * ux}},
           s);
}

void Svg::text(double x, double y, const std::string& s, double size, Anchor a,
               const std::string& fill, double rotate_deg, bool bold) {
  const char* anchor = a == Anchor::Start ? "start" : a == Anchor::Middle ? "middle" : "end";
  body_ += "<text x=\"" + num(x) + "\" y=\"" + num(y) + "\" font-size=\"" + num(size, 1) +
           "\" text-anchor=\"" + anchor + "\" fill=\"" + xmlEscape(fill) + "\"";
  if (bold) body_ += " font-weight=\"bold\"";
  // Appended piece by piece: "literal" + std::string&& draws a false -Wrestrict from GCC 12 at
  // -O3 (GCC bug 105329), an error under -Werror.
  if (rotate_deg != 0) {
    body_ += " transform=\"rotate(";
    body_ += num(rotate_deg, 1);
    body_ += ' ';
    body_ += num(x);
    body_ += ' ';
    body_ += num(y);
    body_ += ")\"";
  }
  body_ += '>';
  body_ += xmlEscape(s);
  body_ += "</text>";
}

void Svg::pngImage(double x, double y, double w, double h, const std::vector<unsigned char>& png,
                   double opacity) {
  body_ += "<image x=\"" + num(x) + "\" y=\"" + num(y) + "\" width=\"" + num(w) + "\" height=\"" +
           num(h) + "\" preserveAspectRatio=\"none\"" + opacityAttr(opacity) +
           " href=\"data:image/png;base64," + base64(png) + "\"/>";
}

std::string Svg::str() const {
  std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\"";
  if (!id_.empty()) s += " id=\"" + xmlEscape(id_) + "\"";
  s += " width=\"" + num(width_, 0) + "\" height=\"" + num(height_, 0) + "\" viewBox=\"0 0 " +
       num(width_, 0) + " " + num(height_, 0) +
       "\" font-family=\"DejaVu Sans, Arial, sans-serif\">" + body_ + "</svg>";
  return s;
}

std::string base64(const std::vector<unsigned char>& bytes) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (unsigned(bytes[i]) << 16) | (unsigned(bytes[i + 1]) << 8) | bytes[i + 2];
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += k[(v >> 6) & 63];
    out += k[v & 63];
  }
  if (i < bytes.size()) {
    const bool two = i + 1 < bytes.size();
    const unsigned v = (unsigned(bytes[i]) << 16) | (two ? unsigned(bytes[i + 1]) << 8 : 0u);
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += two ? k[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::vector<double> niceTicks(double lo, double hi, int target) {
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return {lo};
  const double raw = (hi - lo) / std::max(target, 1);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (const double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  std::vector<double> t;
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step)
    t.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  return t;
}

Axes::Axes(Svg& svg, double left, double top, double w, double h, Range x, Range y, bool y_up,
           bool equal)
    : svg_(svg), left_(left), top_(top), w_(w), h_(h), x_(x), y_(y), y_up_(y_up) {
  if (!(x_.hi > x_.lo)) x_ = {x_.lo - 1, x_.lo + 1};
  if (!(y_.hi > y_.lo)) y_ = {y_.lo - 1, y_.lo + 1};
  sx_ = w_ / (x_.hi - x_.lo);
  sy_ = h_ / (y_.hi - y_.lo);
  if (equal) {
    const double s = std::min(sx_, sy_);
    const double cx = 0.5 * (x_.lo + x_.hi), cy = 0.5 * (y_.lo + y_.hi);
    x_ = {cx - 0.5 * w_ / s, cx + 0.5 * w_ / s};
    y_ = {cy - 0.5 * h_ / s, cy + 0.5 * h_ / s};
    sx_ = sy_ = s;
  }
}

Eigen::Vector2d Axes::map(double x, double y) const {
  const double px = left_ + (x - x_.lo) * sx_;
  const double py = y_up_ ? top_ + h_ - (y - y_.lo) * sy_ : top_ + (y - y_.lo) * sy_;
  return {px, py};
}

void Axes::draw(const std::string& x_label, const std::string& y_label, const std::string& title,
                int decimals) {
  const auto xt = niceTicks(x_.lo, x_.hi, std::max(2, int(w_ / 70)));
  const auto yt = niceTicks(y_.lo, y_.hi, std::max(2, int(h_ / 45)));
  auto digits = [&](const std::vector<double>& t) {
    if (decimals >= 0) return decimals;
    if (t.size() < 2) return 2;
    const double step = std::abs(t[1] - t[0]);
    return step >= 1 ? 0 : std::min(4, int(std::ceil(-std::log10(step) - 1e-9)));
  };
  const int dx = digits(xt), dy = digits(yt);
  const Stroke grid{"#e3e3e3", 1, {}};
  for (const double v : xt) {
    const auto p = map(v, y_.lo);
    svg_.line(p.x(), top_, p.x(), top_ + h_, grid);
    svg_.text(p.x(), top_ + h_ + 13, num(v, dx), 10, Svg::Anchor::Middle, "#444");
  }
  for (const double v : yt) {
    const auto p = map(x_.lo, v);
    svg_.line(left_, p.y(), left_ + w_, p.y(), grid);
    svg_.text(left_ - 4, p.y() + 3.5, num(v, dy), 10, Svg::Anchor::End, "#444");
  }
  svg_.rect(left_, top_, w_, h_, "none", {"#777", 1, {}});
  if (!x_label.empty())
    svg_.text(left_ + w_ / 2, top_ + h_ + 28, x_label, 11, Svg::Anchor::Middle, "#222");
  if (!y_label.empty())
    svg_.text(left_ - 38, top_ + h_ / 2, y_label, 11, Svg::Anchor::Middle, "#222", -90);
  if (!title.empty()) svg_.text(left_, top_ - 8, title, 12, Svg::Anchor::Start, "#111", 0, true);
}

std::string paletteColour(int i) {
  static const char* k[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                            "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"};
  return k[((i % 10) + 10) % 10];
}

}  // namespace spancal::report
