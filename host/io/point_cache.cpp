// What PC2 and MDD share: frames of float32 x y z in 4-byte words of either byte order, written and read back.
#include "io/point_cache.hpp"

#include <cstdint>

namespace morphcl::detail {

void append_xyz(std::string& out, const FrameBlock& block, int f, bool big_endian) {
  const std::size_t n = static_cast<std::size_t>(block.n_vertices) * 3;
  const std::size_t start = out.size();
  out.resize(start + n * 4);
  char* dst = &out[start];
  const bool swap = big_endian == host_is_little_endian();
  if (block.f32 && block.dim == 3 && !swap) {
    std::memcpy(dst, block.f32 + static_cast<std::size_t>(f) * n, n * 4);
    return;
  }
  for (int i = 0; i < block.n_vertices; ++i)
    for (int c = 0; c < 3; ++c) {
      const float v = c < block.dim ? static_cast<float>(block.at(f, i, c)) : 0.0f;
      std::uint32_t bits;
      std::memcpy(&bits, &v, 4);
      if (swap) bits = __builtin_bswap32(bits);
      std::memcpy(dst + (static_cast<std::size_t>(i) * 3 + c) * 4, &bits, 4);
    }
}

void read_xyz_frames(WordReader& words, FrameData& out, const std::string& path) {
  const std::size_t frame_bytes = static_cast<std::size_t>(out.n_vertices) * 12;
  // Two int32 counts can ask for more than 2^64 bytes: compared by division, so that the product cannot wrap.
  const bool fits = frame_bytes == 0 || static_cast<std::size_t>(out.n_frames) <= words.left() / frame_bytes;
  const std::size_t needed = fits ? static_cast<std::size_t>(out.n_frames) * frame_bytes : SIZE_MAX;
  if (words.left() < needed) {
    const std::size_t complete = frame_bytes ? words.left() / frame_bytes : 0;
    fail_at_byte(path, words.position() + complete * frame_bytes,
                 "expected frame " + std::to_string(complete) + " of " + std::to_string(out.n_frames) + " (" +
                     std::to_string(frame_bytes) + " bytes of float x y z for " + std::to_string(out.n_vertices) +
                     " points), but the file ends after " + std::to_string(words.left() - complete * frame_bytes) +
                     " bytes");
  }
  if (words.left() > needed)
    fail_at_byte(path, words.position() + needed,
                 std::to_string(words.left() - needed) + " bytes past the last frame; expected the file to end");
  out.positions.resize(needed / 4);
  for (std::size_t k = 0; k < out.positions.size(); ++k) {
    const std::size_t value = k % 3, vertex = k / 3 % static_cast<std::size_t>(out.n_vertices);
    const std::size_t frame = k / 3 / static_cast<std::size_t>(out.n_vertices);
    out.positions[k] = words.finite_float("coordinate " + std::string(1, "xyz"[value]) + " of point " +
                                          std::to_string(vertex) + " in frame " + std::to_string(frame));
  }
}

int count_word(WordReader& words, const std::string& path, const std::string& what, int lowest) {
  const std::size_t at = words.position();
  const auto value = words.word<std::int32_t>(what);
  if (value < lowest)
    fail_at_byte(path, at, what + " is " + std::to_string(value) + ", expected at least " + std::to_string(lowest));
  return value;
}

}  // namespace morphcl::detail
