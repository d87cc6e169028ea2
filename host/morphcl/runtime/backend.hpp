#pragma once
// Where a method runs: on an OpenCL device in float or double, or on the Eigen reference (double, no OpenCL).
#include <string>

#include "morphcl/runtime/device.hpp"

namespace morphcl {

struct Backend {
  Device device;  ///< empty (no impl) for the reference
  Precision precision = Precision::f32;

  bool is_reference() const { return !device.valid(); }
  /// "reference (Eigen, double)" or "0:0 'pthread-...' (cpu, float)".
  std::string describe() const;

  /// spec as for Device::open, or "reference"; the precision is checked against the device.
  static Backend open(const std::string& spec, Precision precision);
};

}  // namespace morphcl
