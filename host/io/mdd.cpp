// MDD (big-endian point cache): the frame writer, one file of every frame, resumable, and the reader.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "io/format_writer.hpp"
#include "io/parse.hpp"
#include "io/point_cache.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl {
namespace detail {

std::string mdd_header(int n_vertices, const std::vector<double>& times) {
  std::string out;
  append_word(out, static_cast<std::int32_t>(times.size()), true);
  append_word(out, static_cast<std::int32_t>(n_vertices), true);
  for (const double t : times) append_word(out, static_cast<float>(t), true);
  return out;
}

namespace {

/// Frame f of the block as big-endian float32 x y z per vertex (z = 0 for 2-D frames).
void append_mdd_frame(std::string& out, const FrameBlock& block, int f) { append_xyz(out, block, f, true); }

class MddWriter : public FormatWriter {
 public:
  using FormatWriter::FormatWriter;

  void start(OutFile& file, bool header_present) override {
    if (header_present) return;
    const FrameOutput& o = output_;
    std::vector<double> times;
    // Frame number k (1-based) at k / fps, as GLB times and USDA time codes.
    for (int k = 0; k < o.n_frames; ++k) times.push_back((o.global(k) + 1) / o.spec.fps);
    file.write(mdd_header(o.n_vertices, times));
  }

  void append(OutFile& file, const FrameBlock& block) override {
    std::string bytes;
    for (int f = 0; f < block.n_frames; ++f) {
      bytes.clear();
      append_mdd_frame(bytes, block, f);
      file.write(bytes);
    }
  }
};

}  // namespace

std::unique_ptr<FormatWriter> make_mdd_writer(const FrameOutput& output) { return std::make_unique<MddWriter>(output); }

}  // namespace detail

using detail::count_word;
using detail::fail_at_byte;
using detail::WordReader;

FrameData read_mdd(const std::string& path) {
  const std::string data = detail::read_file(path);
  WordReader words(path, data, true);
  FrameData out;
  out.n_frames = count_word(words, path, "the frame count (big-endian int32)", 0);
  out.n_vertices = count_word(words, path, "the point count (big-endian int32)", 0);
  if (words.left() < static_cast<std::size_t>(out.n_frames) * 4)
    fail_at_byte(path, words.position(),
                 "expected " + std::to_string(out.n_frames) +
                     " frame times (big-endian float), but the file ends after " + std::to_string(words.left()) +
                     " bytes");
  for (int k = 0; k < out.n_frames; ++k)
    out.times.push_back(words.finite_float("the time of frame " + std::to_string(k)));
  detail::read_xyz_frames(words, out, path);
  return out;
}

}  // namespace morphcl
