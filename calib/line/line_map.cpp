#include "calib/line/line_map.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

#include "calib/core/error.hpp"

namespace spancal {

const char* toString(CompletionMethod m) {
  return m == CompletionMethod::AllPointFit ? "all-point fit" : "3-point cross-ratio";
}

Eigen::Vector2d LineImageMap::operator()(double s_mm) const {
  const Eigen::Vector3d h = A * Eigen::Vector2d(s_mm, 1.0);
  return h.head<2>() / h.z();
}

namespace {

void checkInput(const std::vector<double>& s, const std::vector<Eigen::Vector2d>& xn) {
  if (s.size() != xn.size())
    throw InputError("line map: " + std::to_string(s.size()) + " positions but " +
                     std::to_string(xn.size()) + " image points");
  if (s.size() < 3)
    throw SolveError("line map: needs at least 3 imaged bar points, got " +
                     std::to_string(s.size()));
  const auto [lo, hi] = std::minmax_element(s.begin(), s.end());
  if (!(*hi - *lo > 0)) throw SolveError("line map: the bar points coincide along the bar");
}

// Gauss-Newton on the image distance over the 6 entries of A (the scale gauge is removed
// by the pseudo-inverse and a renormalisation each step).
void refine(LineImageMap& m, const std::vector<double>& s, const std::vector<Eigen::Vector2d>& xn) {
  const int n = static_cast<int>(s.size());
  for (int it = 0; it < 5; ++it) {
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(2 * n, 6);
    Eigen::VectorXd r(2 * n);
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d mv(s[i], 1.0);
      const Eigen::Vector3d h = m.A * mv;
      const double den = h.z();
      for (int j = 0; j < 2; ++j) {
        r(2 * i + j) = h(j) / den - xn[i](j);
        // A is column-major: entry (row, col) -> index row + 3 col.
        for (int c = 0; c < 2; ++c) {
          J(2 * i + j, j + 3 * c) = mv(c) / den;
          J(2 * i + j, 2 + 3 * c) = -h(j) * mv(c) / (den * den);
        }
      }
    }
    const Eigen::VectorXd step = J.completeOrthogonalDecomposition().solve(-r);
    Eigen::Map<Eigen::Matrix<double, 6, 1>>(m.A.data()) += step;
    m.A /= m.A.norm();
    if (step.norm() < 1e-14) break;
  }
}

}  // namespace

LineImageMap fitLineMapAllPoints(const std::vector<double>& s,
                                 const std::vector<Eigen::Vector2d>& xn) {
  checkInput(s, xn);
  const int n = static_cast<int>(s.size());
  // Condition both sides: s to zero mean / unit spread, image points Hartley-style.
  double s_mean = 0, x_scale = 0, s_scale = 0;
  Eigen::Vector2d x_mean = Eigen::Vector2d::Zero();
  for (int i = 0; i < n; ++i) s_mean += s[i] / n, x_mean += xn[i] / n;
  for (int i = 0; i < n; ++i)
    s_scale += std::abs(s[i] - s_mean) / n, x_scale += (xn[i] - x_mean).norm() / n;
  if (!(x_scale > 0)) throw SolveError("line map: the imaged bar points coincide");
  // DLT: [x;1] x (A [s;1]) = 0, two rows per point, unknown vec(An) (column-major).
  Eigen::MatrixXd M(2 * n, 6);
  for (int i = 0; i < n; ++i) {
    const double si = (s[i] - s_mean) / s_scale;
    const Eigen::Vector2d xi = (xn[i] - x_mean) / x_scale;
    // rows of A: a0, a1, a2 (each 2 entries at indices r, r+3). Equations:
    //   a0.m - x a2.m = 0,  a1.m - y a2.m = 0
    M.row(2 * i) << si, 0, -xi.x() * si, 1, 0, -xi.x();
    M.row(2 * i + 1) << 0, si, -xi.y() * si, 0, 1, -xi.y();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeFullV);
  Eigen::Matrix<double, 6, 1> a = svd.matrixV().col(5);
  Eigen::Matrix<double, 3, 2> An = Eigen::Map<Eigen::Matrix<double, 3, 2>>(a.data());
  // Undo the conditioning: x = x_scale xn' + x_mean, s' = (s - s_mean) / s_scale.
  Eigen::Matrix3d Tx_inv;
  Tx_inv << x_scale, 0, x_mean.x(), 0, x_scale, x_mean.y(), 0, 0, 1;
  Eigen::Matrix2d Ts;
  Ts << 1.0 / s_scale, -s_mean / s_scale, 0, 1;
  LineImageMap m;
  m.A = Tx_inv * An * Ts;
  m.A /= m.A.norm();
  refine(m, s, xn);
  return m;
}

LineImageMap lineMapCrossRatio3(const std::vector<double>& s,
                                const std::vector<Eigen::Vector2d>& xn) {
  checkInput(s, xn);
  // The three points the paper's eq. (1) needs: the extreme ones and the one nearest the
  // middle (best conditioned choice).
  std::vector<int> order(s.size());
  for (size_t i = 0; i < s.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return s[a] < s[b]; });
  const int ia = order.front(), ic = order.back();
  const double s_mid = 0.5 * (s[ia] + s[ic]);
  int ib = order[1];
  for (size_t k = 1; k + 1 < order.size(); ++k)
    if (std::abs(s[order[k]] - s_mid) < std::abs(s[ib] - s_mid)) ib = order[k];
  const Eigen::Vector2d a = xn[ia];
  const Eigen::Vector2d ac = xn[ic] - a;
  const double len = ac.norm();
  if (!(len > 0)) throw SolveError("line map: the imaged bar points coincide");
  const Eigen::Vector2d u = ac / len;
  // Positions along the image line of a, b (projected onto line a-c) and c.
  const double t[3] = {0.0, (xn[ib] - a).dot(u), len};
  const double sv[3] = {s[ia], s[ib], s[ic]};
  // Exact 1-D homography t = (h0 s + h1) / (h2 s + 1) through the three pairs; it is what the
  // cross-ratio r(A, B, C, X) = r(a, b, c, x) evaluates for every X.
  Eigen::Matrix3d M;
  Eigen::Vector3d rhs;
  for (int k = 0; k < 3; ++k) {
    M.row(k) << sv[k], 1.0, -t[k] * sv[k];
    rhs(k) = t[k];
  }
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(M);
  if (!lu.isInvertible()) throw SolveError("line map: the 3 points do not fix a projective map");
  const Eigen::Vector3d h = lu.solve(rhs);
  // x = a + u t  ->  x ~ [a (h2 s + 1) + u (h0 s + h1); h2 s + 1].
  LineImageMap m;
  m.A.col(0) << a * h(2) + u * h(0), h(2);
  m.A.col(1) << a + u * h(1), 1.0;
  m.A /= m.A.norm();
  return m;
}

LineImageMap fitLineMap(CompletionMethod method, const std::vector<double>& s,
                        const std::vector<Eigen::Vector2d>& xn) {
  return method == CompletionMethod::AllPointFit ? fitLineMapAllPoints(s, xn)
                                                 : lineMapCrossRatio3(s, xn);
}

std::vector<double> lineMapResiduals(const LineImageMap& map, const std::vector<double>& s,
                                     const std::vector<Eigen::Vector2d>& xn) {
  std::vector<double> r(s.size());
  for (size_t i = 0; i < s.size(); ++i) r[i] = (map(s[i]) - xn[i]).norm();
  return r;
}

}  // namespace spancal
