// Choosing where a method runs.
#include "morphcl/runtime/backend.hpp"

namespace morphcl {

std::string Backend::describe() const {
  if (is_reference()) return "reference (Eigen, double)";
  const auto& i = device.info();
  return i.index() + " '" + i.name + "' (" + i.type + ", " + (precision == Precision::f32 ? "float" : "double") + ")";
}

Backend Backend::open(const std::string& spec, Precision precision) {
  Backend b;
  b.precision = precision;
  if (morphcl::is_reference(spec)) {
    b.precision = Precision::f64;
    return b;
  }
  b.device = Device::open(spec);
  b.device.require(precision);
  return b;
}

}  // namespace morphcl
