#pragma once
// `morphcl info`: the report of analyze_shape, correspondence_differences and estimate_run, as text or JSON.
#include <cstdio>
#include <string>
#include <vector>

namespace morphcl {

/// Reads every input, prints the report on `out` (plain text, or one JSON document with `json`) and returns the exit
/// code: 0, also when the shapes do not correspond (the report says so).
int run_info(const std::vector<std::string>& inputs, int n_frames, bool json, std::FILE* out);

}  // namespace morphcl
