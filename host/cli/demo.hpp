#pragma once
// `morphcl demo`: every method on built-in shapes, with no input at all.
#include <ostream>
#include <string>

#include "morphcl/runtime/backend.hpp"
#include "morphcl/io/preview.hpp"

namespace morphcl {

/// Writes the demo's frames (and the mask and weights files it used, as examples of those formats) under `dir`,
/// and reports what it wrote, where it ran and how long it took on `report`. Each job also gets a contact sheet of
/// 8 of its frames, <dir>/preview-<job>.png, written by `preview` (default: write_preview, which draws the mesh jobs
/// only; the command line passes a writer that also draws the 2-D ones).
void run_demo(const Backend& backend, const std::string& dir, std::ostream& report, const PreviewWriter& preview = {});

}  // namespace morphcl
