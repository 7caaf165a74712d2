#pragma once
// The interface every extrinsics solver offers (method R here, method L later): a solver is
// built from its method's input (cameras, target, observations) and options, and solve()
// returns the shared result type. Keeping it this small lets the CLI, quality gates and
// studies run any method without knowing its data.
#include <string>

#include "calib/core/extrinsics.hpp"

namespace spancal {

class ExtrinsicsSolver {
 public:
  virtual ~ExtrinsicsSolver() = default;
  // e.g. "R-closed-form", "R-joint"; equals ExtrinsicsSolution::method of the result.
  virtual std::string method() const = 0;
  // T_base_cam of every camera with residuals and covariance. Throws SolveError (or
  // InputError) with a message naming the camera / placement at fault; never returns a
  // partial or default result.
  virtual ExtrinsicsSolution solve() const = 0;
};

}  // namespace spancal
