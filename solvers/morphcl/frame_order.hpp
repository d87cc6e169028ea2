#pragma once
// The order in which a run's frames are solved when each pass starts from the frames solved before it.
#include <vector>

namespace morphcl {

/// Passes over the offsets 0 .. count - 1 (each offset once): the first and the last frame, then the frame halfway
/// between, then the frames halfway between solved ones, halving the gap down to 1 (3, 1, 2, 4, 8, ... frames). A
/// start projected onto the frames already solved is then always one that interpolates, never one that
/// extrapolates.
inline std::vector<std::vector<int>> bisection_passes(int count) {
  std::vector<std::vector<int>> passes;
  if (count <= 0) return passes;
  std::vector<char> done(static_cast<std::size_t>(count), 0);
  std::vector<int> first{0};
  if (count > 1) first.push_back(count - 1);
  for (const int f : first) done[static_cast<std::size_t>(f)] = 1;
  passes.push_back(first);
  int gap = 1;
  while (gap < count - 1) gap *= 2;
  for (gap /= 2; gap >= 1; gap /= 2) {
    std::vector<int> pass;
    for (int k = gap; k < count; k += 2 * gap)
      if (!done[static_cast<std::size_t>(k)]) pass.push_back(k);
    for (const int f : pass) done[static_cast<std::size_t>(f)] = 1;
    if (!pass.empty()) passes.push_back(pass);
  }
  return passes;
}

}  // namespace morphcl
