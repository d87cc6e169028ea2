// The single-file animation formats PC2, MDD and USDA (writing their bytes, and reading them back), the NPY reader,
// and read_frames, which picks a reader by extension. GLB is in io_gltf.cpp.
#include "io/io_anim.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "io/io_internal.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl {
namespace detail {
namespace {

bool little_endian_host() {
  const std::uint16_t probe = 1;
  unsigned char first = 0;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

/// Appends the 4 bytes of `value` (a float or int32) in the requested byte order.
template <typename T>
void append_word(std::string& out, T value, bool big_endian) {
  static_assert(sizeof(T) == 4, "PC2 and MDD words are 4 bytes");
  char bytes[4];
  std::memcpy(bytes, &value, 4);
  if (big_endian == little_endian_host()) std::reverse(bytes, bytes + 4);
  out.append(bytes, 4);
}

/// Frame f of the block as float32 x y z per vertex (z = 0 for 2-D frames), in the requested byte order. Float
/// 3-D frames in the host's order are copied whole; the rest goes value by value.
void append_xyz(std::string& out, const FrameBlock& block, int f, bool big_endian) {
  const std::size_t n = static_cast<std::size_t>(block.n_vertices) * 3;
  const std::size_t start = out.size();
  out.resize(start + n * 4);
  char* dst = &out[start];
  const bool swap = big_endian == little_endian_host();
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

void append_float_text(std::string& out, float value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, 9);
  out.append(buffer, result.ptr);
}

void append_double_text(std::string& out, double value) {
  char buffer[40];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

}  // namespace

std::string pc2_header(int n_vertices, int n_frames, double start_frame, double sample_rate) {
  std::string out("POINTCACHE2\0", 12);
  append_word(out, std::int32_t{1}, false);
  append_word(out, static_cast<std::int32_t>(n_vertices), false);
  append_word(out, static_cast<float>(start_frame), false);
  append_word(out, static_cast<float>(sample_rate), false);
  append_word(out, static_cast<std::int32_t>(n_frames), false);
  return out;
}

void append_pc2_frame(std::string& out, const FrameBlock& block, int f) { append_xyz(out, block, f, false); }

std::string mdd_header(int n_vertices, const std::vector<double>& times) {
  std::string out;
  append_word(out, static_cast<std::int32_t>(times.size()), true);
  append_word(out, static_cast<std::int32_t>(n_vertices), true);
  for (const double t : times) append_word(out, static_cast<float>(t), true);
  return out;
}

void append_mdd_frame(std::string& out, const FrameBlock& block, int f) { append_xyz(out, block, f, true); }

std::string usda_header(const Eigen::MatrixXi& faces, int n_vertices, bool polygon, double start_code, double end_code,
                        double fps) {
  std::string out = "#usda 1.0\n(\n    defaultPrim = \"morph\"\n    startTimeCode = ";
  append_double_text(out, start_code);
  out += "\n    endTimeCode = ";
  append_double_text(out, end_code);
  out += "\n    timeCodesPerSecond = ";
  append_double_text(out, fps);
  out += "\n    upAxis = \"Y\"\n)\n\ndef Mesh \"morph\"\n{\n    int[] faceVertexCounts = [";
  // A 2-D polygon is one face of every vertex, in order.
  const Eigen::Index n_faces = polygon ? (n_vertices > 0 ? 1 : 0) : faces.rows();
  for (Eigen::Index t = 0; t < n_faces; ++t) {
    if (t) out += ", ";
    out += polygon ? std::to_string(n_vertices) : "3";
  }
  out += "]\n    int[] faceVertexIndices = [";
  if (polygon) {
    for (int i = 0; i < n_vertices; ++i) out += (i ? ", " : "") + std::to_string(i);
  } else {
    for (Eigen::Index t = 0; t < faces.rows(); ++t)
      for (int c = 0; c < 3; ++c) out += (t || c ? ", " : "") + std::to_string(faces(t, c));
  }
  out += "]\n    uniform token subdivisionScheme = \"none\"\n    point3f[] points.timeSamples = {\n";
  return out;
}

void append_usda_frame(std::string& out, const FrameBlock& block, int f, double time_code) {
  out += "        ";
  append_double_text(out, time_code);
  out += ": [";
  for (int i = 0; i < block.n_vertices; ++i) {
    out += i ? ", (" : "(";
    for (int c = 0; c < 3; ++c) {
      if (c) out += ", ";
      append_float_text(out, c < block.dim ? static_cast<float>(block.at(f, i, c)) : 0.0f);
    }
    out += ')';
  }
  out += "],\n";
}

std::string usda_footer() { return "    }\n}\n"; }

}  // namespace detail

// ---------------------------------------------------------------------------------------------------- readers

namespace {

[[noreturn]] void fail_at_byte(const std::string& path, std::size_t byte, const std::string& what) {
  throw Error(Exit::data, path + ": byte " + std::to_string(byte) + ": " + what);
}

/// Reads 4-byte words of one byte order, failing with the offset and what was expected when the file ends.
class WordReader {
 public:
  WordReader(const std::string& path, const std::string& data, bool big_endian)
      : path_(path), data_(data), big_endian_(big_endian) {}

  std::size_t position() const { return at_; }
  std::size_t left() const { return data_.size() - at_; }

  template <typename T>
  T word(const std::string& what) {
    if (left() < 4)
      fail_at_byte(path_, at_, "expected " + what + " (4 bytes), but the file ends after " + std::to_string(left()));
    char bytes[4];
    std::memcpy(bytes, data_.data() + at_, 4);
    if (big_endian_ == detail::little_endian_host()) std::reverse(bytes, bytes + 4);
    T value;
    std::memcpy(&value, bytes, 4);
    at_ += 4;
    return value;
  }

  float finite_float(const std::string& what) {
    const std::size_t at = at_;
    const float value = word<float>(what);
    if (!std::isfinite(value)) fail_at_byte(path_, at, what + " is not a finite number");
    return value;
  }

 private:
  const std::string& path_;
  const std::string& data_;
  bool big_endian_;
  std::size_t at_ = 0;
};

/// Reads n_frames frames of n_vertices float32 x y z, naming the frame and vertex where the data ends.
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

}  // namespace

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
  read_xyz_frames(words, out, path);
  for (int k = 0; k < out.n_frames; ++k) out.times.push_back(start + k * out.rate);
  return out;
}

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
  read_xyz_frames(words, out, path);
  return out;
}

namespace {

/// A cursor over our USDA text: the few constructs that usda_header and append_usda_frame write, with line numbers.
class UsdaCursor {
 public:
  UsdaCursor(const std::string& path, const std::string& text) : path_(path), text_(text) {}

  [[noreturn]] void fail(const std::string& what) const {
    long line = 1 + static_cast<long>(std::count(text_.begin(), text_.begin() + static_cast<long>(at_), '\n'));
    throw Error(Exit::data, path_ + ":" + std::to_string(line) + ": " + what);
  }

  void skip_space() {
    while (at_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[at_]))) ++at_;
  }
  bool at_end() {
    skip_space();
    return at_ >= text_.size();
  }
  bool peek(char c) {
    skip_space();
    return at_ < text_.size() && text_[at_] == c;
  }
  void expect(char c, const std::string& context) {
    if (!peek(c)) fail("expected '" + std::string(1, c) + "' " + context + ", found " + found());
    ++at_;
  }
  /// Moves past the next occurrence of `text`; false (nothing moved) when there is none.
  bool find(const std::string& what) {
    const std::size_t p = text_.find(what, at_);
    if (p == std::string::npos) return false;
    at_ = p + what.size();
    return true;
  }
  std::size_t position() const { return at_; }
  void seek(std::size_t at) { at_ = at; }

  double number(const std::string& what) {
    skip_space();
    double value = 0.0;
    const char* begin = text_.data() + at_;
    const auto result = std::from_chars(begin, text_.data() + text_.size(), value);
    if (result.ec != std::errc() || !std::isfinite(value))
      fail("expected " + what + " (a finite number), found " + found());
    at_ += static_cast<std::size_t>(result.ptr - begin);
    return value;
  }
  long long integer(const std::string& what) {
    skip_space();
    long long value = 0;
    const char* begin = text_.data() + at_;
    const auto result = std::from_chars(begin, text_.data() + text_.size(), value);
    if (result.ec != std::errc()) fail("expected " + what + " (an integer), found " + found());
    at_ += static_cast<std::size_t>(result.ptr - begin);
    return value;
  }
  std::vector<long long> integer_list(const std::string& what) {
    std::vector<long long> values;
    expect('[', "to open " + what);
    while (!peek(']')) {
      if (!values.empty()) expect(',', "between the values of " + what);
      values.push_back(integer(what));
    }
    ++at_;
    return values;
  }

 private:
  std::string found() const {
    if (at_ >= text_.size()) return "the end of the file";
    std::string token = text_.substr(at_, std::min<std::size_t>(16, text_.size() - at_));
    token = token.substr(0, token.find('\n'));
    return "'" + token + "'";
  }

  const std::string& path_;
  const std::string& text_;
  std::size_t at_ = 0;
};

}  // namespace

FrameData read_usda(const std::string& path) {
  const std::string text = detail::read_file(path);
  UsdaCursor in(path, text);
  if (text.rfind("#usda 1.0", 0) != 0) in.fail("expected the first line '#usda 1.0'");
  FrameData out;
  const std::size_t start = in.position();
  if (in.find("timeCodesPerSecond")) {
    in.expect('=', "after timeCodesPerSecond");
    out.rate = in.number("timeCodesPerSecond");
  }
  in.seek(start);
  if (!in.find("faceVertexCounts")) in.fail("expected 'int[] faceVertexCounts = [...]'");
  in.expect('=', "after faceVertexCounts");
  const std::vector<long long> counts = in.integer_list("faceVertexCounts");
  if (!in.find("faceVertexIndices")) in.fail("expected 'int[] faceVertexIndices = [...]' after faceVertexCounts");
  in.expect('=', "after faceVertexIndices");
  const std::size_t indices_at = in.position();
  const std::vector<long long> indices = in.integer_list("faceVertexIndices");
  long long corners = 0;
  for (const long long c : counts) {
    if (c < 3) in.fail("a face of " + std::to_string(c) + " corners in faceVertexCounts, expected at least 3");
    if (c > static_cast<long long>(indices.size()) - corners)
      in.fail("faceVertexCounts adds up to more than the " + std::to_string(indices.size()) +
              " corners of faceVertexIndices");
    corners += c;
  }
  if (corners != static_cast<long long>(indices.size()))
    in.fail("faceVertexCounts adds up to " + std::to_string(corners) + " corners, but faceVertexIndices has " +
            std::to_string(indices.size()));
  if (!in.find("points.timeSamples")) in.fail("expected 'point3f[] points.timeSamples = { ... }'");
  in.expect('=', "after points.timeSamples");
  in.expect('{', "to open points.timeSamples");
  while (!in.peek('}')) {
    out.times.push_back(in.number("a time code"));
    if (out.times.size() > 1 && !(out.times.back() > out.times[out.times.size() - 2]))
      in.fail("time code " + std::to_string(out.times.back()) + " does not follow the one before in increasing order");
    in.expect(':', "after the time code");
    in.expect('[', "to open the points of a time sample");
    int n = 0;
    while (!in.peek(']')) {
      if (n) in.expect(',', "between points");
      in.expect('(', "to open a point");
      for (int c = 0; c < 3; ++c) {
        if (c) in.expect(',', "between a point's coordinates");
        // point3f: the text is read as the float it stands for.
        const std::string what = std::string("coordinate ") + "xyz"[c] + " of point " + std::to_string(n);
        const auto value = static_cast<float>(in.number(what));
        if (!std::isfinite(value)) in.fail(what + " is beyond the float range of point3f");
        out.positions.push_back(static_cast<double>(value));
      }
      in.expect(')', "to close a point");
      ++n;
    }
    in.expect(']', "to close the points of a time sample");
    if (out.times.size() == 1) {
      out.n_vertices = n;
    } else if (n != out.n_vertices) {
      in.fail("a time sample of " + std::to_string(n) + " points, expected " + std::to_string(out.n_vertices) +
              " as in the first");
    }
    if (!in.peek('}')) in.expect(',', "between time samples");
  }
  in.expect('}', "to close points.timeSamples");
  out.n_frames = static_cast<int>(out.times.size());
  for (const long long i : indices) {
    if (i < 0 || i >= out.n_vertices) {
      in.seek(indices_at);
      in.fail("a face index " + std::to_string(i) + " in faceVertexIndices, expected one in [0, " +
              std::to_string(out.n_vertices) + ")");
    }
  }
  const bool triangles = std::all_of(counts.begin(), counts.end(), [](long long c) { return c == 3; });
  out.faces.resize(triangles ? static_cast<Eigen::Index>(counts.size()) : 0, 3);
  if (triangles)
    for (Eigen::Index t = 0; t < out.faces.rows(); ++t)
      for (int c = 0; c < 3; ++c) out.faces(t, c) = static_cast<int>(indices[static_cast<std::size_t>(t * 3 + c)]);
  return out;
}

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
  if (!detail::little_endian_host()) throw Error(Exit::software, "reading NPY needs a little-endian host");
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

FrameData read_frames(const std::string& path) {
  const std::string ext = detail::lower_extension(path);
  if (ext == "pc2") return read_pc2(path);
  if (ext == "mdd") return read_mdd(path);
  if (ext == "usda") return read_usda(path);
  if (ext == "glb") return read_glb(path);
  if (ext == "npy") return read_npy(path);
  throw Error(Exit::usage,
              path + ": unknown animation extension '" + ext + "' (expected .pc2, .mdd, .usda, .glb or .npy)");
}

}  // namespace morphcl
