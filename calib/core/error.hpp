#pragma once
// Errors raised by spancal. Every message names what a person must look at (file, line,
// camera, placement) and what is wrong; nothing is silently replaced by a default.
#include <stdexcept>
#include <string>

namespace spancal {

// Input that cannot be used as given: a file, a key, an image, a configuration value.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Data that is well-formed but cannot determine the answer (degenerate geometry, too few
// points, a solve that did not converge).
class SolveError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace spancal
