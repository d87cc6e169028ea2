#pragma once
// `morphcl demo`: every method on built-in shapes, with no input at all.
#include <ostream>
#include <string>

#include "backend.hpp"

namespace morphcl {

/// Writes the demo's frames (and the mask and weights files it used, as examples of those formats) under `dir`,
/// and reports what it wrote, where it ran and how long it took on `report`.
void run_demo(const Backend& backend, const std::string& dir, std::ostream& report);

}  // namespace morphcl
