// NPY (numpy's array file): the frame writer, one array of shape (#frames, #V, dim) in the blocks' precision,
// resumable, and the reader.
#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <system_error>

#include "io/format_writer.hpp"
#include "io/parse.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl {
namespace detail {

std::string npy_header(Precision precision, int n_frames, int n_vertices, int dim) {
  std::string dict = std::string("{'descr': '") + (precision == Precision::f32 ? "<f4" : "<f8") +
                     "', 'fortran_order': False, 'shape': (" + std::to_string(n_frames) + ", " +
                     std::to_string(n_vertices) + ", " + std::to_string(dim) + "), }";
  constexpr std::size_t prefix = 10;  // magic, version, header length
  const std::size_t total = (prefix + dict.size() + 1 + 63) / 64 * 64;
  dict.append(total - prefix - dict.size() - 1, ' ');
  dict += '\n';
  const auto length = static_cast<std::uint16_t>(dict.size());
  std::string header = "\x93NUMPY";
  header += '\x01';
  header += '\x00';
  header += static_cast<char>(length & 0xff);
  header += static_cast<char>(length >> 8);
  return header + dict;
}

namespace {

class NpyWriter : public FormatWriter {
 public:
  using FormatWriter::FormatWriter;

  void start(OutFile&, bool header_present) override { header_present_ = header_present; }

  void append(OutFile& file, const FrameBlock& block) override {
    const FrameOutput& o = output_;
    if (!started_) {
      precision_ = block.precision();
      if (!header_present_) file.write(npy_header(precision_, o.n_frames, o.n_vertices, o.dim));
      started_ = true;
    } else if (block.precision() != precision_) {
      writer_misuse("blocks of one NPY file must all have the same precision");
    }
    const std::size_t total = static_cast<std::size_t>(block.n_frames) * block.values_per_frame();
    if (host_is_little_endian()) {
      // The block is the file's bytes already: written straight from it.
      if (block.f32) {
        file.write(block.f32, total * sizeof(float));
      } else {
        file.write(block.f64, total * sizeof(double));
      }
      return;
    }
    constexpr std::size_t chunk = 1 << 18;  // values per write
    std::string bytes;
    for (std::size_t start = 0; start < total; start += chunk) {
      const std::size_t n = std::min(chunk, total - start);
      bytes.clear();
      if (block.f32) {
        append_little_endian(bytes, block.f32 + start, n);
      } else {
        append_little_endian(bytes, block.f64 + start, n);
      }
      file.write(bytes);
    }
  }

  void finish(OutFile& file) override {
    // No block came (no frames): the header of an empty float32 array.
    if (!started_ && !header_present_)
      file.write(npy_header(Precision::f32, output_.n_frames, output_.n_vertices, output_.dim));
  }

 private:
  bool started_ = false;         ///< the header is written: it waits for the first block's precision
  bool header_present_ = false;  ///< resumed: the .partial file's header is written already
  Precision precision_ = Precision::f32;
};

}  // namespace

std::unique_ptr<FormatWriter> make_npy_writer(const FrameOutput& output) { return std::make_unique<NpyWriter>(output); }

}  // namespace detail

using detail::fail_at_byte;

FrameData read_npy(const std::string& path) {
  const std::string data = detail::read_file(path);
  if (data.size() < 10 || data.compare(0, 6, "\x93NUMPY") != 0 || data[6] != '\x01' || data[7] != '\x00')
    fail_at_byte(path, 0, "expected the NPY version 1.0 signature \\x93NUMPY\\x01\\x00");
  const std::size_t length =
      static_cast<unsigned char>(data[8]) | static_cast<std::size_t>(static_cast<unsigned char>(data[9])) << 8;
  if (data.size() < 10 + length)
    fail_at_byte(path, 10, "expected a header of " + std::to_string(length) + " bytes, but the file ends first");
  const std::string header = data.substr(10, length);
  const bool f4 = header.find("'descr': '<f4'") != std::string::npos;
  const bool f8 = header.find("'descr': '<f8'") != std::string::npos;
  if (!f4 && !f8) fail_at_byte(path, 10, "expected 'descr': '<f4' or '<f8' in the header");
  if (header.find("'fortran_order': False") == std::string::npos)
    fail_at_byte(path, 10, "expected 'fortran_order': False in the header");
  const std::size_t shape_at = header.find("'shape': (");
  long long dims[3] = {0, 0, 0};
  if (shape_at == std::string::npos) fail_at_byte(path, 10, "expected 'shape': (frames, vertices, dim) in the header");
  const char* p = header.data() + shape_at + 10;
  const char* end = header.data() + header.size();
  for (int d = 0; d < 3; ++d) {
    while (p < end && (*p == ' ' || *p == ',')) ++p;
    const auto result = std::from_chars(p, end, dims[d]);
    if (result.ec != std::errc() || dims[d] < 0 || dims[d] > std::numeric_limits<int>::max())
      fail_at_byte(path, 10 + static_cast<std::size_t>(p - header.data()),
                   "expected the shape (frames, vertices, dim)");
    p = result.ptr;
  }
  if (dims[2] != 2 && dims[2] != 3) fail_at_byte(path, 10, "a shape whose last dimension is not 2 or 3");
  FrameData out;
  out.n_frames = static_cast<int>(dims[0]);
  out.n_vertices = static_cast<int>(dims[1]);
  out.dim = static_cast<int>(dims[2]);
  // Frames of no vertices take no bytes, so the file's size cannot bound their count (nor the memory of their times).
  if (dims[1] == 0 && dims[0] > 0)
    fail_at_byte(path, 10,
                 "a shape of " + std::to_string(dims[0]) + " frames of 0 vertices, expected at least 1 vertex");
  const std::size_t size = f4 ? 4 : 8;
  // Each dimension is below 2^31 and the last at most 3, so the count fits; its bytes are compared by division.
  const std::size_t n = static_cast<std::size_t>(dims[0]) * static_cast<std::size_t>(dims[1]) *
                        static_cast<std::size_t>(dims[2]);
  const std::size_t at = 10 + length;
  if ((data.size() - at) / size != n || (data.size() - at) % size != 0)
    fail_at_byte(path, at,
                 "expected " + std::to_string(n) + " values of " + std::to_string(size) +
                     " bytes for the shape, found " + std::to_string(data.size() - at) + " bytes");
  if (!detail::host_is_little_endian()) throw Error(Exit::software, "reading NPY needs a little-endian host");
  out.positions.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    if (f4) {
      float v;
      std::memcpy(&v, data.data() + at + 4 * k, 4);
      out.positions[k] = v;
    } else {
      std::memcpy(&out.positions[k], data.data() + at + 8 * k, 8);
    }
  }
  for (int k = 0; k < out.n_frames; ++k) out.times.push_back(k);
  return out;
}

}  // namespace morphcl
