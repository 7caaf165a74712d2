#pragma once
// The names of the ten intrinsic parameters, in the order every vector, covariance row and file
// of them uses (docs/conventions.md): CameraIntrinsics::linearArray() — fx fy cx cy skew, px —
// then Distortion::asArray() — k1 k2 p1 p2 k3, unitless. One list for files, reports and
// messages.
#include <array>

namespace spancal {

inline constexpr std::array<const char*, 10> kIntrinsicNames = {"fx", "fy", "cx", "cy", "skew",
                                                                "k1", "k2", "p1", "p2", "k3"};

}  // namespace spancal
