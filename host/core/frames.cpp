// The finiteness check of frame blocks.
#include <cmath>

#include "morphcl/frames.hpp"

namespace morphcl {
namespace {

template <typename Real>
std::optional<NonFinite> first_non_finite(const Real* values, const FrameBlock& block) {
  const std::size_t per_frame = block.values_per_frame();
  const std::size_t n = static_cast<std::size_t>(block.n_frames) * per_frame;
  if (!copy_any_non_finite(values, static_cast<Real*>(nullptr), n)) return std::nullopt;
  for (std::size_t k = 0; k < n; ++k)
    if (!std::isfinite(values[k])) {
      const std::size_t within = k % per_frame;
      NonFinite bad;
      bad.frame = block.first_frame + static_cast<int>(k / per_frame);
      bad.vertex = static_cast<int>(within / static_cast<std::size_t>(block.dim));
      bad.coordinate = static_cast<int>(within % static_cast<std::size_t>(block.dim));
      bad.value = static_cast<double>(values[k]);
      return bad;
    }
  return std::nullopt;
}

}  // namespace

std::optional<NonFinite> first_non_finite(const FrameBlock& block) {
  return block.f32 ? first_non_finite(block.f32, block) : first_non_finite(block.f64, block);
}

}  // namespace morphcl
