#pragma once
// A small SVG writer for the calibration report: shapes and text appended to one <svg>
// element, written as well-formed XML (every attribute quoted, text escaped), so the report is
// valid XHTML with its plots inline. Coordinates in SVG user units (px), y down.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace spancal::report {

// Escapes &, <, >, " and ' for XML text and attribute values.
std::string xmlEscape(const std::string& s);
// Fixed-point number with `decimals` digits (no locale, "-0" printed as "0").
std::string num(double v, int decimals = 2);

struct Stroke {
  std::string colour = "#333";
  double width = 1;
  std::string dash;  // e.g. "4 3"; empty: solid
};

class Svg {
 public:
  Svg(double width, double height, std::string id = {});
  double width() const { return width_; }
  double height() const { return height_; }

  void line(double x1, double y1, double x2, double y2, const Stroke& s = {});
  void rect(double x, double y, double w, double h, const std::string& fill,
            const Stroke& s = {"none", 0, {}}, double opacity = 1);
  void circle(double cx, double cy, double r, const std::string& fill,
              const Stroke& s = {"none", 0, {}}, double opacity = 1);
  void polyline(const std::vector<Eigen::Vector2d>& pts, const Stroke& s, bool closed = false,
                const std::string& fill = "none", double opacity = 1);
  // An arrow from (x1, y1) to (x2, y2) with a head of `head` px.
  void arrow(double x1, double y1, double x2, double y2, const Stroke& s, double head = 4);
  enum class Anchor { Start, Middle, End };
  void text(double x, double y, const std::string& s, double size = 11, Anchor a = Anchor::Start,
            const std::string& fill = "#222", double rotate_deg = 0, bool bold = false);
  // An embedded raster image (PNG bytes, base64-encoded here).
  void pngImage(double x, double y, double w, double h, const std::vector<unsigned char>& png,
                double opacity = 1);
  // Raw, already well-formed SVG content (e.g. a <g> built elsewhere).
  void raw(const std::string& xml) { body_ += xml; }

  std::string str() const;

 private:
  double width_, height_;
  std::string id_;
  std::string body_;
};

std::string base64(const std::vector<unsigned char>& bytes);

// A linear mapping of a data rectangle onto a plot area, with axes, ticks and labels.
struct Range {
  double lo = 0, hi = 1;
};
// About `target` round tick values covering [lo, hi] (steps of 1, 2 or 5 × 10^k).
std::vector<double> niceTicks(double lo, double hi, int target = 5);

class Axes {
 public:
  // Plot area in SVG px (left, top, width, height). y_up: data y grows upwards (plots);
  // false: downwards (image coordinates). equal: one data unit is the same length on x and y
  // (the ranges are widened to keep the aspect).
  Axes(Svg& svg, double left, double top, double w, double h, Range x, Range y, bool y_up = true,
       bool equal = false);
  Eigen::Vector2d map(double x, double y) const;
  double scaleX() const { return sx_; }  // px per data unit
  const Range& x() const { return x_; }
  const Range& y() const { return y_; }
  // Frame, grid lines at the ticks, tick labels, axis labels and a title above.
  void draw(const std::string& x_label, const std::string& y_label, const std::string& title,
            int decimals = -1);

 private:
  Svg& svg_;
  double left_, top_, w_, h_;
  Range x_, y_;
  bool y_up_;
  double sx_ = 1, sy_ = 1;
};

// Colours for cameras / placements: a qualitative palette, cycled.
std::string paletteColour(int i);

}  // namespace spancal::report
