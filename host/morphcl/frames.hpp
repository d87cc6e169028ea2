#pragma once
// A view of a block of consecutive frames as computed on a device or by the reference.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <optional>
#include <type_traits>
#include <vector>

namespace morphcl {

enum class Precision { f32, f64 };

/// pi, to double precision (C++17 has no std::numbers).
constexpr double kPi = 3.14159265358979323846;

/// The transition parameter of frame f of a run of n_frames: t_f = f / (n_frames - 1); a single frame has t = 0.
inline double frame_time(int f, int n_frames) { return n_frames > 1 ? static_cast<double>(f) / (n_frames - 1) : 0.0; }
/// t_f of every frame of a run of n_frames.
inline std::vector<double> frame_times(int n_frames) {
  std::vector<double> ts(static_cast<std::size_t>(std::max(0, n_frames)));
  for (int f = 0; f < n_frames; ++f) ts[static_cast<std::size_t>(f)] = frame_time(f, n_frames);
  return ts;
}

/// Where each frame is placed, where a method fixes the shape only up to a translation (intrinsic, ARAP).
enum class Anchor {
  centroid,  ///< the frame's vertex centroid follows (1 - t) c_P + t c_Q (the default: no vertex is special)
  vertex,    ///< vertex anchor_vertex follows (1 - t) p_K + t q_K (Sederberg's choice, with K = 0)
};

struct FrameBlock {
  int first_frame = 0;  ///< index of the block's first frame in the whole run
  int n_frames = 0;
  int n_vertices = 0;
  int dim = 3;
  /// #n_frames by #n_vertices by dim, row-major; exactly one of the two is set.
  const float* f32 = nullptr;
  const double* f64 = nullptr;
  /// Optional per-vertex normals, #n_frames by #n_vertices by 3, in the precision of the positions (normals_f32
  /// with f32, normals_f64 with f64); null when the block carries none.
  const float* normals_f32 = nullptr;
  const double* normals_f64 = nullptr;

  Precision precision() const { return f32 ? Precision::f32 : Precision::f64; }
  std::size_t values_per_frame() const { return static_cast<std::size_t>(n_vertices) * dim; }
  /// Coordinate c of vertex i in frame f of the block (0 <= f < n_frames).
  double at(int f, int i, int c) const {
    const std::size_t k = static_cast<std::size_t>(f) * values_per_frame() + static_cast<std::size_t>(i) * dim + c;
    return f32 ? static_cast<double>(f32[k]) : f64[k];
  }
  bool has_normals() const { return normals_f32 != nullptr || normals_f64 != nullptr; }
  /// Coordinate c of vertex i's normal in frame f of the block (has_normals() must hold).
  double normal_at(int f, int i, int c) const {
    const std::size_t k = (static_cast<std::size_t>(f) * n_vertices + static_cast<std::size_t>(i)) * 3 + c;
    return normals_f32 ? static_cast<double>(normals_f32[k]) : normals_f64[k];
  }
};

/// A value of a block that is not finite, and where it is.
struct NonFinite {
  int frame = 0;  ///< the frame's index in the whole run (block.first_frame plus its place in the block)
  int vertex = 0;
  int coordinate = 0;
  double value = 0;  ///< Inf, -Inf or NaN
};

/// Whether in[0, n) holds an Inf or NaN (its exponent bits all set), while copying it to out (converted) unless
/// out is null: one pass of integer tests that the compiler vectorises with the copy.
template <typename In, typename Out = In>
bool copy_any_non_finite(const In* in, Out* out, std::size_t n) {
  static_assert(std::is_same_v<In, float> || std::is_same_v<In, double>, "float or double values");
  using Bits = std::conditional_t<sizeof(In) == 4, std::uint32_t, std::uint64_t>;
  constexpr Bits exponent = sizeof(In) == 4 ? Bits(0x7f800000u) : Bits(0x7ff0000000000000ull);
  Bits any = 0;
  for (std::size_t k = 0; k < n; ++k) {
    Bits b;
    std::memcpy(&b, in + k, sizeof b);
    any |= static_cast<Bits>((b & exponent) == exponent);
    if (out) out[k] = static_cast<Out>(in[k]);
  }
  return any != 0;
}

/// The first position value of `block` that is Inf or NaN, or nothing when every one is finite: one pass of
/// integer tests on the exponent bits, which the compiler vectorises (a few percent of writing the block), then a
/// search only on failure.
std::optional<NonFinite> first_non_finite(const FrameBlock& block);

/// Receives blocks in increasing frame order; the block's memory is valid only during the call.
using FrameSink = std::function<void(const FrameBlock&)>;

}  // namespace morphcl
