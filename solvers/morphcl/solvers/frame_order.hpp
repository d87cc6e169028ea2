#pragma once
// The order in which a run's frames are solved when each pass starts from the frames solved before it.
#include <algorithm>
#include <utility>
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

/// One pass of a block of frames solved in bisection order, in the run's frame numbers.
struct FramePass {
  std::vector<int> frames;
  bool first_of_run = false;  ///< the run's very first pass (its frames start cold)
  bool more_follow = false;   ///< frames of the run are solved after this pass (they may start from its solutions)
};

/// bisection_passes of the block [first, first + count) of a run of n_frames frames.
inline std::vector<FramePass> bisection_schedule(int first, int count, int n_frames) {
  std::vector<FramePass> schedule;
  const auto passes = bisection_passes(count);
  for (std::size_t p = 0; p < passes.size(); ++p) {
    FramePass pass;
    for (const int k : passes[p]) pass.frames.push_back(first + k);
    pass.first_of_run = p == 0 && first == 0;
    pass.more_follow = p + 1 < passes.size() || first + count < n_frames;
    schedule.push_back(std::move(pass));
  }
  return schedule;
}

/// The schedule with its passes from `from` on merged into one (their frames in increasing order, `first_of_run`
/// the first one's, `more_follow` the last one's): for when the frames solved so far start the rest so well that
/// more passes would add only each pass's own costs. A schedule with at most one pass from `from` on is returned as
/// it is.
inline std::vector<FramePass> merge_passes_from(std::vector<FramePass> schedule, std::size_t from) {
  if (from + 1 >= schedule.size()) return schedule;
  FramePass rest;
  for (std::size_t p = from; p < schedule.size(); ++p)
    rest.frames.insert(rest.frames.end(), schedule[p].frames.begin(), schedule[p].frames.end());
  std::sort(rest.frames.begin(), rest.frames.end());
  rest.first_of_run = schedule[from].first_of_run;
  rest.more_follow = schedule.back().more_follow;
  schedule.resize(from);
  schedule.push_back(std::move(rest));
  return schedule;
}

/// The schedule with its pass `index` cut into passes of at most max_frames consecutive frames of it (in its
/// order): the first keeps `first_of_run`, the last `more_follow`, and those between have frames after them.
inline std::vector<FramePass> split_pass(std::vector<FramePass> schedule, std::size_t index, int max_frames) {
  if (index >= schedule.size() || max_frames < 1 ||
      schedule[index].frames.size() <= static_cast<std::size_t>(max_frames))
    return schedule;
  const FramePass whole = schedule[index];
  std::vector<FramePass> parts;
  for (std::size_t at = 0; at < whole.frames.size(); at += static_cast<std::size_t>(max_frames)) {
    FramePass part;
    const std::size_t end = std::min(whole.frames.size(), at + static_cast<std::size_t>(max_frames));
    part.frames.assign(whole.frames.begin() + static_cast<std::ptrdiff_t>(at),
                       whole.frames.begin() + static_cast<std::ptrdiff_t>(end));
    part.first_of_run = at == 0 && whole.first_of_run;
    part.more_follow = end < whole.frames.size() || whole.more_follow;
    parts.push_back(std::move(part));
  }
  schedule.erase(schedule.begin() + static_cast<std::ptrdiff_t>(index));
  schedule.insert(schedule.begin() + static_cast<std::ptrdiff_t>(index), parts.begin(), parts.end());
  return schedule;
}

}  // namespace morphcl
