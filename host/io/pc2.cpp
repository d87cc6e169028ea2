// PC2 (Blender's point cache): the frame writer, one file of every frame, resumable, and the reader.
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "io/format_writer.hpp"
#include "io/parse.hpp"
#include "io/point_cache.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl {
namespace detail {

std::string pc2_header(int n_vertices, int n_frames, double start_frame, double sample_rate) {
  std::string out("POINTCACHE2\0", 12);
  append_word(out, std::int32_t{1}, false);
  append_word(out, static_cast<std::int32_t>(n_vertices), false);
  append_word(out, static_cast<float>(start_frame), false);
  append_word(out, static_cast<float>(sample_rate), false);
  append_word(out, static_cast<std::int32_t>(n_frames), false);
  return out;
}

namespace {

/// Frame f of the block as float32 x y z per vertex, little-endian (z = 0 for 2-D frames).
void append_pc2_frame(std::string& out, const FrameBlock& block, int f) { append_xyz(out, block, f, false); }

class Pc2Writer : public FormatWriter {
 public:
  using FormatWriter::FormatWriter;

  void start(OutFile& file, bool header_present) override {
    if (header_present) return;
    const FrameOutput& o = output_;
    const int first = o.n_frames > 0 ? o.global(0) : 0;
    // Blender reads start_frame and sample_rate: evenly spaced frames keep their spacing, others get 1.
    int step = o.n_frames > 1 ? o.global(1) - o.global(0) : 1;
    for (int k = 2; k < o.n_frames; ++k)
      if (o.global(k) - o.global(k - 1) != step) step = 1;
    file.write(pc2_header(o.n_vertices, o.n_frames, first + 1, step));
  }

  void append(OutFile& file, const FrameBlock& block) override {
    if (block.f32 && block.dim == 3 && host_is_little_endian()) {
      // Float 3-D frames in the host's (little-endian) order are PC2's bytes: the whole block in one write.
      file.write(block.f32, static_cast<std::size_t>(block.n_frames) * block.values_per_frame() * sizeof(float));
      return;
    }
    std::string bytes;
    for (int f = 0; f < block.n_frames; ++f) {
      bytes.clear();
      append_pc2_frame(bytes, block, f);
      file.write(bytes);
    }
  }
};

}  // namespace

std::unique_ptr<FormatWriter> make_pc2_writer(const FrameOutput& output) { return std::make_unique<Pc2Writer>(output); }

}  // namespace detail

using detail::count_word;
using detail::fail_at_byte;
using detail::WordReader;

FrameData read_pc2(const std::string& path) {
  const std::string data = detail::read_file(path);
  if (data.size() < 12 || std::memcmp(data.data(), "POINTCACHE2\0", 12) != 0)
    fail_at_byte(path, 0, "expected the PC2 signature \"POINTCACHE2\" and a NUL byte");
  WordReader words(path, data, false);
  words.word<std::int32_t>("");  // the signature, checked above
  words.word<std::int32_t>("");
  words.word<std::int32_t>("");
  const std::size_t version_at = words.position();
  const auto version = words.word<std::int32_t>("the version (int32)");
  if (version != 1) fail_at_byte(path, version_at, "version " + std::to_string(version) + ", expected 1");
  FrameData out;
  out.n_vertices = count_word(words, path, "the point count (int32)", 0);
  const double start = words.finite_float("the start frame (float)");
  out.rate = words.finite_float("the sample rate (float)");
  const std::size_t samples_at = words.position();
  out.n_frames = count_word(words, path, "the sample count (int32)", 0);
  // Samples of no points take no bytes, so the file's size cannot bound their count (nor the memory of their times).
  if (out.n_vertices == 0 && out.n_frames > 0)
    fail_at_byte(path, samples_at, std::to_string(out.n_frames) + " samples of 0 points, expected at least 1 point");
  detail::read_xyz_frames(words, out, path);
  for (int k = 0; k < out.n_frames; ++k) out.times.push_back(start + k * out.rate);
  return out;
}

}  // namespace morphcl
