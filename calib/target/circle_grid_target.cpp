#include "calib/target/circle_grid_target.hpp"

#include <string>

#include "calib/core/error.hpp"

namespace spancal {

namespace {
void require(bool ok, const std::string& what) {
  if (!ok) throw InputError("circle-grid target: " + what);
}
}  // namespace

CircleGridTarget::CircleGridTarget(const CircleGridTargetConfig& c) : config_(c) {
  require(c.cols >= 3 && c.rows >= 3 && c.cols % 2 == 1 && c.rows % 2 == 1,
          "cols and rows must be odd and at least 3 (got " + std::to_string(c.cols) + "x" +
              std::to_string(c.rows) + ")");
  require(c.pitch_x_mm > 0 && c.pitch_y_mm > 0, "pitch must be positive");
  require(c.small_diameter_mm > 0, "small diameter must be positive");
  const double A = c.large_diameter_mm, C = c.normal_diameter_mm, B = c.small_diameter_mm;
  require(A >= 2 * C && 2 * C >= 4 * B,
          "diameters must follow A >= 2C >= 4B (A=" + std::to_string(A) +
              ", C=" + std::to_string(C) + ", B=" + std::to_string(B) + ")");
  const double min_pitch = std::min(c.pitch_x_mm, c.pitch_y_mm);
  require(A / 2 + C / 2 < min_pitch,
          "a large circle would touch its neighbour (A/2 + C/2 >= pitch)");
  require(c.plate_margin_mm >= A / 2, "plate margin must hold the large circles");

  const int N = c.cols, M = c.rows;
  circles_.reserve(static_cast<size_t>(N * M));
  for (int j = 1; j <= M; ++j) {
    for (int i = 1; i <= N; ++i) {
      TargetCircle t;
      t.id = idOf(i, j);
      t.i = i;
      t.j = j;
      t.centre_target =
          Eigen::Vector3d((i - (N + 1) / 2) * c.pitch_x_mm, (j - (M + 1) / 2) * c.pitch_y_mm, 0.0);
      t.kind = CircleKind::Normal;
      t.diameter_mm = C;
      if ((i == 1 && j == M) || (i == N && j == (M + 1) / 2)) {
        t.kind = CircleKind::Large;
        t.diameter_mm = A;
      } else if (i == (N + 1) / 2 && j == (M + 1) / 2) {
        t.kind = CircleKind::Small;
        t.diameter_mm = B;
      }
      circles_.push_back(t);
    }
  }
}

int CircleGridTarget::smallId() const {
  return idOf((config_.cols + 1) / 2, (config_.rows + 1) / 2);
}
int CircleGridTarget::largeOnXAxisId() const { return idOf(config_.cols, (config_.rows + 1) / 2); }
int CircleGridTarget::largeCornerId() const { return idOf(1, config_.rows); }

}  // namespace spancal
