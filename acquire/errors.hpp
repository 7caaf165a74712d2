#pragma once
// Errors raised by spancal_acquire. Messages name the camera (label and selector) or GPIO line
// and what a person should check. acquire/ does not depend on calib/, so these are its own.
#include <stdexcept>

namespace spancal::acquire {

// A configuration value that cannot be applied as given (unknown pixel format, a feature the
// camera does not have, a GPIO line that does not exist).
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A device that cannot be reached or that failed (open, register access, socket).
class DeviceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace spancal::acquire
