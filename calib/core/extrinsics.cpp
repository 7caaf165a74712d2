#include "calib/core/extrinsics.hpp"

#include <algorithm>
#include <cmath>

namespace spancal {

CameraSigma cameraSigma(const Eigen::Matrix<double, 6, 6>& covariance) {
  // A trace rounded below zero (a held block) is no variance, not a NaN.
  return {std::sqrt(std::max(0.0, covariance.bottomRightCorner<3, 3>().trace())),
          std::sqrt(std::max(0.0, covariance.topLeftCorner<3, 3>().trace())) * kRadToArcsec};
}

CameraSigma cameraSigma(const CameraExtrinsics& c) { return cameraSigma(c.covariance); }

}  // namespace spancal
