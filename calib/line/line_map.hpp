#pragma once
// Completion of the bar's image (Liu, Zhang, Wei 2008, section 2.2, eq. 1).
//
// The image of a straight bar under a pinhole camera is a 1-D projective map from the
// position s along the bar (mm) to the image line: x ~ A [s 1]^T, A a 3x2 matrix (5 degrees
// of freedom: 2 for the image line, 3 for the 1-D homography on it). The paper fixes it with
// the cross-ratio of 3 imaged points (eq. 1): any 4 collinear points keep their cross-ratio,
// so 3 points with known positions give the image of every other point, including those
// outside the field of view. `fitLineMap` instead fits A by least squares through ALL
// visible points (DLT, then Gauss-Newton on the image distance), which averages the
// detection noise; bench/line/study_line measures the difference and the all-point fit is
// the default.
//
// Everything here is in undistorted normalised image coordinates (x = X/Z, y = Y/Z).
#include <Eigen/Core>
#include <vector>

namespace spancal {

enum class CompletionMethod {
  AllPointFit,  // least-squares 1-D projective map through every visible point (default)
  CrossRatio3,  // the paper: exact map through the first, middle and last visible point
};
const char* toString(CompletionMethod m);

struct LineImageMap {
  Eigen::Matrix<double, 3, 2> A = Eigen::Matrix<double, 3, 2>::Zero();  // x ~ A [s 1]^T
  // Image (normalised coordinates) of the bar point at s mm.
  Eigen::Vector2d operator()(double s_mm) const;
};

// s: positions along the bar (mm), xn: their normalised image points, same order; at least
// 3 points (SolveError otherwise, or when the points do not span a line).
LineImageMap fitLineMap(CompletionMethod method, const std::vector<double>& s,
                        const std::vector<Eigen::Vector2d>& xn);
LineImageMap fitLineMapAllPoints(const std::vector<double>& s,
                                 const std::vector<Eigen::Vector2d>& xn);
LineImageMap lineMapCrossRatio3(const std::vector<double>& s,
                                const std::vector<Eigen::Vector2d>& xn);

// Distances (normalised units) of the points from the map's prediction.
std::vector<double> lineMapResiduals(const LineImageMap& map, const std::vector<double>& s,
                                     const std::vector<Eigen::Vector2d>& xn);

}  // namespace spancal
