// Writing frames: output naming, and FrameWriter, which never leaves a finished-looking file that is incomplete.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "io_internal.hpp"
#include "morphcl/io.hpp"

namespace morphcl {
namespace {

bool format_from_extension(const std::string& ext, FrameFormat& format) {
  if (ext == "obj") {
    format = FrameFormat::obj;
  } else if (ext == "ply") {
    format = FrameFormat::ply;
  } else if (ext == "off") {
    format = FrameFormat::off;
  } else if (ext == "txt" || ext == "xy") {
    format = FrameFormat::polygon;
  } else if (ext == "npy") {
    format = FrameFormat::npy;
  } else if (ext == "svg") {
    format = FrameFormat::svg;
  } else {
    return false;
  }
  return true;
}

/// Why `pattern` is not a printf pattern with exactly one integer conversion (and "%%" otherwise); "" if it is.
std::string pattern_problem(const std::string& pattern) {
  if (pattern.find('\0') != std::string::npos) return "it contains a NUL character";
  const std::string_view p = pattern;
  int conversions = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p[i] != '%') continue;
    if (++i == p.size()) return "it ends with a lone '%'";
    if (p[i] == '%') continue;
    while (i < p.size() && std::string_view("-+ #0").find(p[i]) != std::string_view::npos) ++i;
    std::size_t digits = 0;
    for (; i < p.size() && p[i] >= '0' && p[i] <= '9'; ++i) ++digits;
    if (i < p.size() && p[i] == '.') {
      for (++i; i < p.size() && p[i] >= '0' && p[i] <= '9'; ++i) ++digits;
    }
    if (digits > 3 || (i < p.size() && p[i] == '*')) return "its field width is not a number below 1000";
    if (i == p.size()) return "its last conversion is incomplete";
    if (std::string_view("diuoxX").find(p[i]) == std::string_view::npos) {
      return std::string("'%") + p[i] + "' is not an integer conversion (use %d or %04d, or %% for a '%')";
    }
    ++conversions;
  }
  if (conversions != 1) {
    return "it has " + std::to_string(conversions) + " integer conversions, expected exactly one (like %04d)";
  }
  return "";
}

int frame_digits(int n_frames) {
  int digits = 1;
  for (long long limit = 10; limit <= n_frames; limit *= 10) ++digits;
  return std::max(4, digits);
}

std::string escape_percent(const std::string& text) {
  std::string out;
  for (const char c : text) {
    out += c;
    if (c == '%') out += '%';
  }
  return out;
}

void check_shape_format(const Shape& shape, FrameFormat format) {
  const std::string source = shape.source.empty() ? std::string("the shape") : shape.source;
  const bool mesh_format = format == FrameFormat::obj || format == FrameFormat::ply || format == FrameFormat::off;
  const bool polygon_format = format == FrameFormat::polygon || format == FrameFormat::svg;
  if (shape.is_polygon() && mesh_format) {
    throw Error(Exit::usage, source + " is a 2-D polygon: it cannot be written as " + extension_of(format) +
                                 " (use txt, svg or npy)");
  }
  if (!shape.is_polygon() && polygon_format) {
    throw Error(Exit::usage, source + " is a mesh: it cannot be written as " + extension_of(format) +
                                 " (use obj, ply, off or npy)");
  }
}

std::string make_directory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir)) {
    const std::string why = ec ? ec.message() : std::string("it exists and is not a directory");
    throw Error(Exit::cant_create, "cannot create directory " + dir + ": " + why);
  }
  return dir;
}

bool host_is_little_endian() {
  const std::uint16_t probe = 1;
  unsigned char first = 0;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

/// Appends `n` values as little-endian bytes, whatever the host's byte order.
template <typename T>
void append_little_endian(std::string& out, const T* values, std::size_t n) {
  const std::size_t start = out.size();
  out.resize(start + n * sizeof(T));
  char* dst = &out[start];
  std::memcpy(dst, values, n * sizeof(T));
  if (host_is_little_endian()) return;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t a = 0, b = sizeof(T) - 1; a < b; ++a, --b)
      std::swap(dst[i * sizeof(T) + a], dst[i * sizeof(T) + b]);
  }
}

void append_number(std::string& out, double value, Precision precision) {
  char buffer[40];
  const auto result =
      precision == Precision::f32
          ? std::to_chars(buffer, buffer + sizeof buffer, static_cast<float>(value), std::chars_format::general, 9)
          : std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, 17);
  out.append(buffer, result.ptr);
}

/// The shortest text that reads back as exactly `value`.
void append_shortest(std::string& out, double value) {
  char buffer[40];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

/// One axis of an SVG viewBox: [min, min + size] holds [lo - margin, hi + margin], with min + size computed in
/// double (as a reader does) never short of hi + margin.
struct ViewSpan {
  double min = 0.0;
  double size = 0.0;
};

ViewSpan view_span(double lo, double hi, double margin) {
  ViewSpan span;
  span.min = lo - margin;
  const double top = hi + margin;
  span.size = top - span.min;
  for (int step = 0; step < 64 && span.min + span.size < top; ++step) {
    span.size = std::nextafter(span.size, std::numeric_limits<double>::infinity());
  }
  return span;
}

/// The start of a standalone SVG 1.1 document that shows the frame whose vertices lie in [x0, x1] by [y0, y1]:
/// a viewBox with a margin of 5% of the larger side, +y up (the polygon is drawn in a group that flips y), and
/// the polygon element up to its points attribute's opening quote.
std::string svg_start(double x0, double x1, double y0, double y1) {
  double extent = std::max(x1 - x0, y1 - y0);
  if (!(extent > 0.0)) extent = std::max({std::abs(x0), std::abs(x1), std::abs(y0), std::abs(y1)});  // one point
  if (!(extent > 0.0) || !std::isfinite(extent)) extent = 1.0;
  const ViewSpan x = view_span(x0, x1, 0.05 * extent);
  const ViewSpan y = view_span(-y1, -y0, 0.05 * extent);  // the flipped y of the vertices
  const double longest = std::max(x.size, y.size);
  const auto pixels = [&](double size) {
    const double px = 512.0 * size / longest;
    return std::to_string(std::isfinite(px) ? std::max(1L, std::lround(px)) : 512L);
  };

  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"no\"?>\n"
                    "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" +
                    pixels(x.size) + "\" height=\"" + pixels(y.size) + "\" viewBox=\"";
  const double box[4] = {x.min, y.min, x.size, y.size};
  for (int k = 0; k < 4; ++k) {
    if (k) out += ' ';
    append_shortest(out, box[k]);
  }
  out += "\">\n<g transform=\"scale(1,-1)\">\n<polygon fill=\"none\" stroke=\"black\" stroke-width=\"";
  append_shortest(out, 0.005 * extent);
  out += "\" stroke-linejoin=\"round\" points=\"";
  return out;
}

/// A file being written; removed again unless it was committed under its final name.
class OutFile {
 public:
  OutFile() = default;
  OutFile(const OutFile&) = delete;
  OutFile& operator=(const OutFile&) = delete;
  ~OutFile() { discard(); }

  void create(const std::string& path) {
    discard();
    file_ = std::fopen(path.c_str(), "wb");
    if (!file_) throw Error(Exit::cant_create, "cannot create " + path + ": " + std::strerror(errno));
    path_ = path;
  }
  bool is_open() const { return file_ != nullptr; }

  void write(const std::string& bytes) {
    if (bytes.empty()) return;
    errno = 0;
    if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) fail_write();
  }

  void close() {
    if (!file_) return;
    errno = 0;
    const bool failed = std::ferror(file_) != 0;
    const int status = std::fclose(file_);
    file_ = nullptr;
    if (failed || status != 0) fail_write();
  }

  /// Closes the file and renames it to `final_path`; from then on it is no longer ours to remove.
  void commit(const std::string& final_path) {
    close();
    if (std::rename(path_.c_str(), final_path.c_str()) != 0) {
      const int saved_errno = errno;
      discard();
      throw Error(Exit::cant_create,
                  "cannot rename " + path_ + " to " + final_path + ": " + std::strerror(saved_errno));
    }
    path_.clear();
  }

  /// Gives up the file: the caller takes over its removal.
  std::string release() {
    close();
    std::string path = path_;
    path_.clear();
    return path;
  }

  void discard() noexcept {
    if (file_) std::fclose(file_);
    file_ = nullptr;
    if (!path_.empty()) std::remove(path_.c_str());
    path_.clear();
  }

 private:
  [[noreturn]] void fail_write() {
    const std::string why = errno ? std::strerror(errno) : "write error";
    throw Error(Exit::io, "cannot write " + path_ + ": " + why);
  }

  std::FILE* file_ = nullptr;
  std::string path_;
};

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

}  // namespace

FrameFormat parse_frame_format(const std::string& name) {
  std::string lower = name;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  FrameFormat format = FrameFormat::obj;
  if (lower != "xy" && format_from_extension(lower, format)) return format;
  throw Error(Exit::usage, "unknown frame format '" + name + "': expected obj, ply, off, txt, svg or npy");
}

FrameFormat frame_format_from_path(const std::string& path, FrameFormat fallback) {
  FrameFormat format = fallback;
  return format_from_extension(detail::lower_extension(path), format) ? format : fallback;
}

const char* extension_of(FrameFormat format) {
  switch (format) {
    case FrameFormat::obj: return "obj";
    case FrameFormat::ply: return "ply";
    case FrameFormat::off: return "off";
    case FrameFormat::polygon: return "txt";
    case FrameFormat::npy: return "npy";
    case FrameFormat::svg: return "svg";
  }
  return "obj";
}

OutputSpec make_output_spec(const std::string& output, const std::string& format_name, const std::string& stem,
                            const Shape& first_shape, int n_frames) {
  if (output.empty()) throw Error(Exit::usage, "the output path is empty");
  const bool is_pattern = output.find('%') != std::string::npos;
  FrameFormat implied = FrameFormat::obj;
  const bool has_implied = format_from_extension(detail::lower_extension(output), implied);

  OutputSpec spec;
  if (!format_name.empty()) {
    spec.format = parse_frame_format(format_name);
    if (has_implied && implied != spec.format) {
      throw Error(Exit::usage, "the output " + output + " has the extension of " + extension_of(implied) +
                                   " files, but the format is " + extension_of(spec.format));
    }
  } else {
    spec.format = has_implied ? implied : (first_shape.is_polygon() ? FrameFormat::polygon : FrameFormat::obj);
  }
  check_shape_format(first_shape, spec.format);
  const std::string number = "%0" + std::to_string(frame_digits(n_frames)) + "d";
  const std::string name = escape_percent(stem.empty() ? std::string("frame") : stem);

  if (is_pattern) {
    const std::string problem = pattern_problem(output);
    if (!problem.empty()) throw Error(Exit::usage, "bad output pattern '" + output + "': " + problem);
    if (spec.format == FrameFormat::npy) {
      throw Error(Exit::usage, "bad output pattern '" + output + "': NPY output is a single file, not a pattern");
    }
    spec.pattern = output;
  } else if (has_implied && spec.format == FrameFormat::npy) {
    spec.pattern = output;
  } else if (has_implied) {
    const std::size_t dot = output.rfind('.');
    spec.pattern = output.substr(0, dot) + "." + number + output.substr(dot);
  } else {
    const std::filesystem::path dir = make_directory(output);
    const std::string file =
        spec.format == FrameFormat::npy ? name + ".npy" : name + "." + number + "." + extension_of(spec.format);
    spec.pattern = (dir / file).string();
  }
  return spec;
}

std::string frame_path(const OutputSpec& spec, int frame) {
  if (spec.format == FrameFormat::npy) return spec.pattern;
  const std::string problem = pattern_problem(spec.pattern);
  if (!problem.empty()) throw Error(Exit::usage, "bad output pattern '" + spec.pattern + "': " + problem);
  const int number = frame + 1;
  const int length = std::snprintf(nullptr, 0, spec.pattern.c_str(), number);
  if (length < 0) throw Error(Exit::usage, "bad output pattern '" + spec.pattern + "'");
  std::string path(static_cast<std::size_t>(length) + 1, '\0');
  std::snprintf(&path[0], path.size(), spec.pattern.c_str(), number);
  path.resize(static_cast<std::size_t>(length));
  return path;
}

// ---------------------------------------------------------------------------------------------------- writer

struct FrameWriter::State {
  struct Pending {
    std::string part;
    std::string final_path;
  };

  OutputSpec spec;
  Eigen::MatrixXi faces;
  int n_vertices = 0;
  int dim = 3;
  int n_frames = 0;
  int next_frame = 0;
  bool finished = false;
  std::vector<Pending> pending;  ///< complete frame files waiting for finish(), in frame order
  std::vector<std::string> written;
  OutFile npy;
  bool npy_started = false;
  Precision npy_precision = Precision::f32;

  ~State() {
    for (const Pending& p : pending) std::remove(p.part.c_str());
  }

  [[noreturn]] static void misuse(const std::string& what) { throw Error(Exit::software, "FrameWriter: " + what); }

  void write_frame_file(const FrameBlock& block, int f) {
    const int frame = block.first_frame + f;
    const std::string final_path = frame_path(spec, frame);
    const std::string part = final_path + ".part";
    const Precision precision = block.precision();
    OutFile out;
    out.create(part);

    constexpr std::size_t flush_at = 1 << 20;
    std::string buffer;
    const auto flush = [&](bool force) {
      if (force || buffer.size() >= flush_at) {
        out.write(buffer);
        buffer.clear();
      }
    };
    const auto vertex_line = [&](const char* prefix, int i) {
      buffer += prefix;
      for (int c = 0; c < dim; ++c) {
        if (c) buffer += ' ';
        append_number(buffer, block.at(f, i, c), precision);
      }
      buffer += '\n';
      flush(false);
    };
    const auto face_line = [&](const char* prefix, int t, int base) {
      buffer += prefix;
      for (int c = 0; c < 3; ++c) {
        if (c) buffer += ' ';
        buffer += std::to_string(faces(t, c) + base);
      }
      buffer += '\n';
      flush(false);
    };

    const int n_faces = static_cast<int>(faces.rows());
    switch (spec.format) {
      case FrameFormat::obj:
        for (int i = 0; i < n_vertices; ++i) vertex_line("v ", i);
        for (int t = 0; t < n_faces; ++t) face_line("f ", t, 1);
        break;
      case FrameFormat::off:
        buffer += "OFF\n" + std::to_string(n_vertices) + " " + std::to_string(n_faces) + " 0\n";
        for (int i = 0; i < n_vertices; ++i) vertex_line("", i);
        for (int t = 0; t < n_faces; ++t) face_line("3 ", t, 0);
        break;
      case FrameFormat::polygon:
        for (int i = 0; i < n_vertices; ++i) vertex_line("", i);
        break;
      case FrameFormat::svg: {
        double x0 = 0.0, x1 = 0.0, y0 = 0.0, y1 = 0.0;
        for (int i = 0; i < n_vertices; ++i) {
          const double x = block.at(f, i, 0);
          const double y = block.at(f, i, 1);
          x0 = i ? std::min(x0, x) : x;
          x1 = i ? std::max(x1, x) : x;
          y0 = i ? std::min(y0, y) : y;
          y1 = i ? std::max(y1, y) : y;
        }
        buffer += svg_start(x0, x1, y0, y1);
        for (int i = 0; i < n_vertices; ++i) {
          if (i) buffer += ' ';
          append_number(buffer, block.at(f, i, 0), precision);
          buffer += ',';
          append_number(buffer, block.at(f, i, 1), precision);
          flush(false);
        }
        buffer += "\"/>\n</g>\n</svg>\n";
        break;
      }
      case FrameFormat::ply: {
        const char* type = precision == Precision::f32 ? "float" : "double";
        buffer += std::string("ply\nformat binary_little_endian 1.0\ncomment written by morphcl\nelement vertex ") +
                  std::to_string(n_vertices) + "\nproperty " + type + " x\nproperty " + type + " y\nproperty " + type +
                  " z\nelement face " + std::to_string(n_faces) +
                  "\nproperty list uchar int vertex_indices\nend_header\n";
        const std::size_t offset = static_cast<std::size_t>(f) * block.values_per_frame();
        if (precision == Precision::f32) {
          append_little_endian(buffer, block.f32 + offset, block.values_per_frame());
        } else {
          append_little_endian(buffer, block.f64 + offset, block.values_per_frame());
        }
        for (int t = 0; t < n_faces; ++t) {
          buffer += '\x03';
          const std::int32_t corners[3] = {faces(t, 0), faces(t, 1), faces(t, 2)};
          append_little_endian(buffer, corners, 3);
          flush(false);
        }
        break;
      }
      case FrameFormat::npy: misuse("an NPY output is not a sequence of files");
    }
    flush(true);
    pending.push_back({out.release(), final_path});
  }

  void append_npy(const FrameBlock& block) {
    if (!npy_started) {
      npy_precision = block.precision();
      npy.write(npy_header(npy_precision, n_frames, n_vertices, dim));
      npy_started = true;
    } else if (block.precision() != npy_precision) {
      misuse("blocks of one NPY file must all have the same precision");
    }
    constexpr std::size_t chunk = 1 << 18;  // values per write
    const std::size_t total = static_cast<std::size_t>(block.n_frames) * block.values_per_frame();
    std::string bytes;
    for (std::size_t start = 0; start < total; start += chunk) {
      const std::size_t n = std::min(chunk, total - start);
      bytes.clear();
      if (block.f32) {
        append_little_endian(bytes, block.f32 + start, n);
      } else {
        append_little_endian(bytes, block.f64 + start, n);
      }
      npy.write(bytes);
    }
  }
};

FrameWriter::FrameWriter(OutputSpec spec, const Shape& topology, int n_frames) {
  auto state = std::make_unique<State>();
  if (n_frames < 0) State::misuse("negative frame count");
  check_shape_format(topology, spec.format);
  state->spec = std::move(spec);
  state->faces = topology.F;
  state->n_vertices = topology.n_vertices();
  state->dim = topology.dim();
  state->n_frames = n_frames;
  if (state->spec.format == FrameFormat::npy) state->npy.create(state->spec.pattern + ".part");
  state_ = std::move(state);
}

FrameWriter::~FrameWriter() = default;

void FrameWriter::write(const FrameBlock& block) {
  State& s = *state_;
  if (s.finished) State::misuse("write() after finish()");
  if ((block.f32 == nullptr) == (block.f64 == nullptr)) State::misuse("a block needs exactly one of f32 and f64");
  if (block.n_vertices != s.n_vertices || block.dim != s.dim) {
    State::misuse("a block of " + std::to_string(block.n_vertices) + " vertices in " + std::to_string(block.dim) +
                  "-D, expected " + std::to_string(s.n_vertices) + " in " + std::to_string(s.dim) + "-D");
  }
  if (block.first_frame != s.next_frame || block.n_frames < 0 || block.n_frames > s.n_frames - s.next_frame) {
    State::misuse("a block of frames " + std::to_string(block.first_frame) + ".." +
                  std::to_string(block.first_frame + block.n_frames - 1) + ", expected it to start at frame " +
                  std::to_string(s.next_frame) + " of " + std::to_string(s.n_frames));
  }
  if (s.spec.format == FrameFormat::npy) {
    s.append_npy(block);
  } else {
    for (int f = 0; f < block.n_frames; ++f) s.write_frame_file(block, f);
  }
  s.next_frame += block.n_frames;
}

std::vector<std::string> FrameWriter::finish() {
  State& s = *state_;
  if (s.finished) return s.written;
  s.finished = true;
  const bool complete = s.next_frame == s.n_frames;
  const std::string missing =
      "only " + std::to_string(s.next_frame) + " of " + std::to_string(s.n_frames) + " frames were computed";

  if (s.spec.format == FrameFormat::npy) {
    if (!complete) {
      s.npy.discard();
      throw Error(Exit::io, s.spec.pattern + ": " + missing + "; nothing was written");
    }
    if (!s.npy_started) s.npy.write(npy_header(Precision::f32, s.n_frames, s.n_vertices, s.dim));
    s.npy.commit(s.spec.pattern);
    s.written.push_back(s.spec.pattern);
    return s.written;
  }

  std::size_t renamed = 0;
  for (; renamed < s.pending.size(); ++renamed) {
    const State::Pending& p = s.pending[renamed];
    if (std::rename(p.part.c_str(), p.final_path.c_str()) != 0) {
      const int saved_errno = errno;
      s.pending.erase(s.pending.begin(), s.pending.begin() + static_cast<std::ptrdiff_t>(renamed));
      throw Error(Exit::cant_create,
                  "cannot rename " + p.part + " to " + p.final_path + ": " + std::strerror(saved_errno));
    }
    s.written.push_back(p.final_path);
  }
  s.pending.clear();
  if (!complete) {
    throw Error(Exit::io, missing + ": the first " + std::to_string(s.written.size()) +
                              " frames were written, the others are missing");
  }
  return s.written;
}

}  // namespace morphcl
