#pragma once
// Method R's planar target (Wu et al. 2018, section 3, Fig. 2): N x M solid circles, N and M
// odd, pitch dx, dy. Circles (1, M) and (N, (M+1)/2) have diameter A (large), the centre
// ((N+1)/2, (M+1)/2) diameter B (small), the rest C, with A >= 2C >= 4B.
//
// Target frame (docs/conventions.md): origin at the centre of the small circle, X towards the
// large circle (N, (M+1)/2), Y towards row M (so the corner circle (1, M) has X < 0, Y > 0),
// Z = X x Y. Circle (i, j), 1-based, sits at X = (i - (N+1)/2) dx, Y = (j - (M+1)/2) dy, Z = 0.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace spancal {

enum class Polarity { WhiteOnBlack, BlackOnWhite };

struct CircleGridTargetConfig {
  int cols = 7;  // N, along X
  int rows = 7;  // M, along Y
  double pitch_x_mm = 60;
  double pitch_y_mm = 60;
  double large_diameter_mm = 60;   // A
  double normal_diameter_mm = 30;  // C
  double small_diameter_mm = 15;   // B
  Polarity polarity = Polarity::WhiteOnBlack;
  double plate_margin_mm = 40;  // plate edge beyond the outer circle centres (rendering only)
};

enum class CircleKind { Normal, Large, Small };

struct TargetCircle {
  int id = 0;                     // (j - 1) * N + (i - 1)
  int i = 0;                      // 1..N
  int j = 0;                      // 1..M
  Eigen::Vector3d centre_target;  // mm, Z = 0
  double diameter_mm = 0;
  CircleKind kind = CircleKind::Normal;
};

class CircleGridTarget {
 public:
  // Throws InputError with the rule that is broken.
  explicit CircleGridTarget(const CircleGridTargetConfig& config);

  const CircleGridTargetConfig& config() const { return config_; }
  int size() const { return static_cast<int>(circles_.size()); }
  const std::vector<TargetCircle>& circles() const { return circles_; }
  const TargetCircle& circle(int id) const { return circles_.at(static_cast<size_t>(id)); }
  int idOf(int i, int j) const { return (j - 1) * config_.cols + (i - 1); }

  int smallId() const;         // the origin
  int largeOnXAxisId() const;  // (N, (M+1)/2)
  int largeCornerId() const;   // (1, M)

 private:
  CircleGridTargetConfig config_;
  std::vector<TargetCircle> circles_;
};

}  // namespace spancal
