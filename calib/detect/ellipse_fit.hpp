#pragma once
// Direct least-squares ellipse fit: Fitzgibbon, Pilu & Fisher, "Direct least square fitting of
// ellipses", IEEE PAMI 21(5), 1999, in the numerically stable form of Halíř & Flusser,
// "Numerically stable direct least squares fitting of ellipses", WSCG 1998 (their eqs. 21–29:
// split design matrix, reduced 3×3 eigenproblem). Points are centred and scaled first.
#include <Eigen/Core>

#include <optional>
#include <vector>

namespace spancal {

struct EllipseFit {
  // Conic A x² + B xy + C y² + D x + E y + F = 0 in the input coordinates, B² − 4AC < 0.
  Eigen::Matrix<double, 6, 1> conic;
  Eigen::Vector2d centre;
  double rms_residual = 0;  // RMS Sampson (first-order geometric) distance of the points
};

// Needs ≥ 6 points not on one conic degenerate to a line pair; nullopt when no ellipse fits.
std::optional<EllipseFit> fitEllipse(const std::vector<Eigen::Vector2d>& points);

}  // namespace spancal
