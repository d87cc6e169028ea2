// The finiteness check of frame blocks.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "morphcl/frames.hpp"

namespace morphcl {
namespace {

template <typename Real>
std::optional<NonFinite> first_non_finite(const Real* values, const FrameBlock& block) {
  const std::size_t per_frame = block.values_per_frame();
  const std::size_t n = static_cast<std::size_t>(block.n_frames) * per_frame;
  // A value is Inf or NaN exactly when its exponent bits are all set.
  using Bits = std::conditional_t<sizeof(Real) == 4, std::uint32_t, std::uint64_t>;
  constexpr Bits exponent = sizeof(Real) == 4 ? Bits(0x7f800000u) : Bits(0x7ff0000000000000ull);
  Bits any = 0;
  for (std::size_t k = 0; k < n; ++k) {
    Bits b;
    std::memcpy(&b, values + k, sizeof b);
    any |= static_cast<Bits>((b & exponent) == exponent);
  }
  if (!any) return std::nullopt;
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
