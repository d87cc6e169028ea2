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

#include "io_anim.hpp"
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
  } else if (ext == "pc2") {
    format = FrameFormat::pc2;
  } else if (ext == "mdd") {
    format = FrameFormat::mdd;
  } else if (ext == "glb") {
    format = FrameFormat::glb;
  } else if (ext == "usda") {
    format = FrameFormat::usda;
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
  const bool mesh_format = format == FrameFormat::obj || format == FrameFormat::ply || format == FrameFormat::off ||
                           format == FrameFormat::glb;
  const bool polygon_format = format == FrameFormat::polygon || format == FrameFormat::svg;
  if (shape.is_polygon() && mesh_format) {
    throw Error(Exit::usage, source + " is a 2-D polygon: it cannot be written as " + extension_of(format) +
                                 " (use txt, svg, npy, pc2, mdd or usda)");
  }
  if (!shape.is_polygon() && polygon_format) {
    throw Error(Exit::usage, source + " is a mesh: it cannot be written as " + extension_of(format) +
                                 " (use obj, ply, off, npy, pc2, mdd, glb or usda)");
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

  void write(const std::string& bytes) { write(bytes.data(), bytes.size()); }
  void write(const void* bytes, std::size_t n) {
    if (n == 0) return;
    errno = 0;
    if (std::fwrite(bytes, 1, n, file_) != n) fail_write();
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
  throw Error(Exit::usage,
              "unknown frame format '" + name + "': expected obj, ply, off, txt, svg, npy, pc2, mdd, glb or usda");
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
    case FrameFormat::pc2: return "pc2";
    case FrameFormat::mdd: return "mdd";
    case FrameFormat::glb: return "glb";
    case FrameFormat::usda: return "usda";
  }
  return "obj";
}

bool is_single_file(FrameFormat format) {
  return format == FrameFormat::npy || format == FrameFormat::pc2 || format == FrameFormat::mdd ||
         format == FrameFormat::glb || format == FrameFormat::usda;
}

bool carries_normals(FrameFormat format) {
  return format == FrameFormat::obj || format == FrameFormat::ply || format == FrameFormat::glb;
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
    if (is_single_file(spec.format)) {
      throw Error(Exit::usage, "bad output pattern '" + output + "': " + extension_of(spec.format) +
                                   " output is a single file, not a pattern");
    }
    spec.pattern = output;
  } else if (has_implied && is_single_file(spec.format)) {
    spec.pattern = output;
  } else if (has_implied) {
    const std::size_t dot = output.rfind('.');
    spec.pattern = output.substr(0, dot) + "." + number + output.substr(dot);
  } else {
    const std::filesystem::path dir = make_directory(output);
    const std::string file = is_single_file(spec.format) ? name + "." + extension_of(spec.format)
                                                         : name + "." + number + "." + extension_of(spec.format);
    spec.pattern = (dir / file).string();
  }
  return spec;
}

std::string frame_path(const OutputSpec& spec, int frame) {
  if (is_single_file(spec.format)) return spec.pattern;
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

// ---------------------------------------------------------------------------------------------------- selection

namespace {

[[noreturn]] void bad_item(const std::string& text, const std::string& item, const std::string& why) {
  throw Error(Exit::usage, "--frames '" + text + "': item '" + item + "': " + why);
}

/// A frame number of an item: digits only, in [1, n_frames].
int frame_number(const std::string& text, const std::string& item, std::string_view digits, int n_frames,
                 const char* what) {
  long long value = 0;
  const auto result = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (digits.empty() || result.ec != std::errc() || result.ptr != digits.data() + digits.size())
    bad_item(text, item, std::string("expected the ") + what + " as a whole number, like 7, 1-100 or 1-100:2");
  if (value < 1 || value > n_frames)
    bad_item(text, item, std::string(what) + " " + std::to_string(value) + " is outside the frames 1-" +
                             std::to_string(n_frames));
  return static_cast<int>(value);
}

}  // namespace

std::vector<int> parse_frame_selection(const std::string& text, int n_frames) {
  std::vector<int> all;
  if (text.find_first_not_of(" \t") == std::string::npos) {
    for (int k = 0; k < n_frames; ++k) all.push_back(k);
    return all;
  }
  std::vector<char> chosen(static_cast<std::size_t>(std::max(0, n_frames)), 0);
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::size_t first = item.find_first_not_of(" \t");
    item = first == std::string::npos ? "" : item.substr(first, item.find_last_not_of(" \t") - first + 1);
    if (item.empty()) bad_item(text, item, "an empty item (items are N, A-B or A-B:S, separated by commas)");
    const std::string_view view = item;
    const std::size_t colon = view.find(':');
    const std::string_view range = view.substr(0, colon);
    const std::size_t dash = range.find('-');
    int step = 1;
    if (colon != std::string_view::npos) {
      if (dash == std::string_view::npos) bad_item(text, item, "a step needs a range: A-B:S");
      long long s = 0;
      const std::string_view digits = view.substr(colon + 1);
      const auto result = std::from_chars(digits.data(), digits.data() + digits.size(), s);
      if (digits.empty() || result.ec != std::errc() || result.ptr != digits.data() + digits.size() || s < 1)
        bad_item(text, item, "the step after ':' must be a whole number >= 1");
      step = static_cast<int>(std::min<long long>(s, n_frames + 1LL));
    }
    const bool single = dash == std::string_view::npos;
    const int a = frame_number(text, item, range.substr(0, dash), n_frames, single ? "frame" : "first frame");
    const int b = single ? a : frame_number(text, item, range.substr(dash + 1), n_frames, "last frame");
    if (b < a) bad_item(text, item, "the range ends before it starts");
    for (long long k = a; k <= b; k += step) chosen[static_cast<std::size_t>(k - 1)] = 1;
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  for (int k = 0; k < n_frames; ++k)
    if (chosen[static_cast<std::size_t>(k)]) all.push_back(k);
  return all;
}

std::vector<int> frames_not_written(const OutputSpec& spec, const std::vector<int>& selection) {
  std::error_code ec;
  if (is_single_file(spec.format)) return std::filesystem::exists(spec.pattern, ec) ? std::vector<int>{} : selection;
  std::vector<int> missing;
  for (const int frame : selection)
    if (!std::filesystem::exists(frame_path(spec, frame), ec)) missing.push_back(frame);
  return missing;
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
  OutFile single;                ///< the file of a single-file format
  bool single_started = false;   ///< its header is written (NPY's waits for the first block's precision)
  Precision single_precision = Precision::f32;
  std::unique_ptr<detail::GlbBuilder> glb;
  std::string ply_faces;         ///< the face element of every PLY frame, made by the first one

  ~State() {
    for (const Pending& p : pending) std::remove(p.part.c_str());
  }

  [[noreturn]] static void misuse(const std::string& what) { throw Error(Exit::software, "FrameWriter: " + what); }

  /// The global (0-based) frame of the writer's k-th frame.
  int global(int k) const { return spec.frames.empty() ? k : spec.frames[static_cast<std::size_t>(k)]; }

  void write_frame_file(const FrameBlock& block, int f) {
    const int frame = global(block.first_frame + f);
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
    const auto normal_line = [&](int i) {
      buffer += "vn ";
      for (int c = 0; c < 3; ++c) {
        if (c) buffer += ' ';
        append_number(buffer, block.normal_at(f, i, c), precision);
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
    // With normals, every corner names its vertex's normal, which has the vertex's index.
    const auto face_line_with_normals = [&](int t) {
      buffer += "f ";
      for (int c = 0; c < 3; ++c) {
        if (c) buffer += ' ';
        const std::string index = std::to_string(faces(t, c) + 1);
        buffer += index + "//" + index;
      }
      buffer += '\n';
      flush(false);
    };

    const int n_faces = static_cast<int>(faces.rows());
    switch (spec.format) {
      case FrameFormat::obj:
        for (int i = 0; i < n_vertices; ++i) vertex_line("v ", i);
        if (spec.normals) {
          for (int i = 0; i < n_vertices; ++i) normal_line(i);
          for (int t = 0; t < n_faces; ++t) face_line_with_normals(t);
        } else {
          for (int t = 0; t < n_faces; ++t) face_line("f ", t, 1);
        }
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
        std::string properties;
        for (const char* name : {"x", "y", "z"}) properties += std::string("property ") + type + " " + name + "\n";
        if (spec.normals)
          for (const char* name : {"nx", "ny", "nz"}) properties += std::string("property ") + type + " " + name + "\n";
        buffer += std::string("ply\nformat binary_little_endian 1.0\ncomment written by morphcl\nelement vertex ") +
                  std::to_string(n_vertices) + "\n" + properties + "element face " + std::to_string(n_faces) +
                  "\nproperty list uchar int vertex_indices\nend_header\n";
        const std::size_t offset = static_cast<std::size_t>(f) * block.values_per_frame();
        if (spec.normals) {
          // x y z nx ny nz per vertex.
          const std::size_t normals_offset = static_cast<std::size_t>(f) * n_vertices * 3;
          for (int i = 0; i < n_vertices; ++i) {
            const std::size_t at = offset + static_cast<std::size_t>(i) * 3;
            const std::size_t n_at = normals_offset + static_cast<std::size_t>(i) * 3;
            if (precision == Precision::f32) {
              append_little_endian(buffer, block.f32 + at, 3);
              append_little_endian(buffer, block.normals_f32 + n_at, 3);
            } else {
              append_little_endian(buffer, block.f64 + at, 3);
              append_little_endian(buffer, block.normals_f64 + n_at, 3);
            }
            flush(false);
          }
        } else if (host_is_little_endian()) {
          // The block's values are the file's bytes already: written straight from it.
          flush(true);
          if (precision == Precision::f32) {
            out.write(block.f32 + offset, block.values_per_frame() * sizeof(float));
          } else {
            out.write(block.f64 + offset, block.values_per_frame() * sizeof(double));
          }
        } else if (precision == Precision::f32) {
          append_little_endian(buffer, block.f32 + offset, block.values_per_frame());
        } else {
          append_little_endian(buffer, block.f64 + offset, block.values_per_frame());
        }
        // Every frame has the same faces: their bytes are made once.
        if (ply_faces.empty() && n_faces > 0) {
          ply_faces.reserve(static_cast<std::size_t>(n_faces) * 13);
          for (int t = 0; t < n_faces; ++t) {
            ply_faces += '\x03';
            const std::int32_t corners[3] = {faces(t, 0), faces(t, 1), faces(t, 2)};
            append_little_endian(ply_faces, corners, 3);
          }
        }
        flush(true);
        out.write(ply_faces);
        break;
      }
      case FrameFormat::npy:
      case FrameFormat::pc2:
      case FrameFormat::mdd:
      case FrameFormat::glb:
      case FrameFormat::usda:
        misuse(std::string("a ") + extension_of(spec.format) + " output is not a sequence of files");
    }
    flush(true);
    pending.push_back({out.release(), final_path});
  }

  /// The header of a single file, where it does not depend on the blocks.
  void start_single() {
    const int first = n_frames > 0 ? global(0) : 0;
    switch (spec.format) {
      case FrameFormat::pc2: {
        // Blender reads start_frame and sample_rate: evenly spaced frames keep their spacing, others get 1.
        int step = n_frames > 1 ? global(1) - global(0) : 1;
        for (int k = 2; k < n_frames; ++k)
          if (global(k) - global(k - 1) != step) step = 1;
        single.write(detail::pc2_header(n_vertices, n_frames, first + 1, step));
        single_started = true;
        break;
      }
      case FrameFormat::mdd: {
        std::vector<double> times;
        for (int k = 0; k < n_frames; ++k) times.push_back(global(k) / spec.fps);
        single.write(detail::mdd_header(n_vertices, times));
        single_started = true;
        break;
      }
      case FrameFormat::usda:
        single.write(detail::usda_header(faces, n_vertices, dim == 2, first + 1,
                                         n_frames > 0 ? global(n_frames - 1) + 1 : 1, spec.fps));
        single_started = true;
        break;
      case FrameFormat::glb:
        glb = std::make_unique<detail::GlbBuilder>(faces, n_vertices, spec.normals);
        if (n_frames > kGlbFrameWarning)
          std::fprintf(stderr,
                       "morphcl: warning: %s: %d frames become %d morph targets; many viewers handle only a few "
                       "hundred: PC2 or NPY suit long sequences\n",
                       spec.pattern.c_str(), n_frames, n_frames);
        break;
      default: break;
    }
  }

  void append_single(const FrameBlock& block) {
    if (spec.format == FrameFormat::npy) {
      if (!single_started) {
        single_precision = block.precision();
        single.write(npy_header(single_precision, n_frames, n_vertices, dim));
        single_started = true;
      } else if (block.precision() != single_precision) {
        misuse("blocks of one NPY file must all have the same precision");
      }
      const std::size_t total = static_cast<std::size_t>(block.n_frames) * block.values_per_frame();
      if (host_is_little_endian()) {
        // The block is the file's bytes already: written straight from it.
        if (block.f32) {
          single.write(block.f32, total * sizeof(float));
        } else {
          single.write(block.f64, total * sizeof(double));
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
        single.write(bytes);
      }
      return;
    }
    if (spec.format == FrameFormat::pc2 && block.f32 && block.dim == 3 && host_is_little_endian()) {
      // Float 3-D frames in the host's (little-endian) order are PC2's bytes: the whole block in one write.
      single.write(block.f32, static_cast<std::size_t>(block.n_frames) * block.values_per_frame() * sizeof(float));
      return;
    }
    std::string bytes;
    for (int f = 0; f < block.n_frames; ++f) {
      const int frame = global(block.first_frame + f);
      bytes.clear();
      switch (spec.format) {
        case FrameFormat::pc2: detail::append_pc2_frame(bytes, block, f); break;
        case FrameFormat::mdd: detail::append_mdd_frame(bytes, block, f); break;
        case FrameFormat::usda: detail::append_usda_frame(bytes, block, f, frame + 1); break;
        case FrameFormat::glb: glb->add_frame(block, f, frame / spec.fps); break;
        default: misuse("not a single-file format");
      }
      single.write(bytes);
    }
  }
};

FrameWriter::FrameWriter(OutputSpec spec, const Shape& topology, int n_frames) {
  auto state = std::make_unique<State>();
  if (n_frames < 0) State::misuse("negative frame count");
  check_shape_format(topology, spec.format);
  if (spec.normals && !carries_normals(spec.format))
    throw Error(Exit::usage, std::string(extension_of(spec.format)) +
                                 " files carry no normals: --normals needs obj, ply or glb");
  if (!spec.frames.empty()) {
    if (static_cast<int>(spec.frames.size()) != n_frames)
      State::misuse("spec.frames lists " + std::to_string(spec.frames.size()) + " frames for a writer of " +
                    std::to_string(n_frames));
    for (std::size_t k = 0; k < spec.frames.size(); ++k)
      if (spec.frames[k] < 0 || (k > 0 && spec.frames[k] <= spec.frames[k - 1]))
        State::misuse("spec.frames must increase from 0 or more");
  }
  if (!(spec.fps > 0.0) || !std::isfinite(spec.fps)) throw Error(Exit::usage, "the frame rate must be positive");
  state->spec = std::move(spec);
  state->faces = topology.F;
  state->n_vertices = topology.n_vertices();
  state->dim = topology.dim();
  state->n_frames = n_frames;
  if (is_single_file(state->spec.format)) {
    state->single.create(state->spec.pattern + ".part");
    state->start_single();
  }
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
  if (s.spec.normals && (block.f32 ? block.normals_f32 == nullptr : block.normals_f64 == nullptr))
    State::misuse("normals were asked for, but a block has none in its precision");
  if (is_single_file(s.spec.format)) {
    s.append_single(block);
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

  if (is_single_file(s.spec.format)) {
    if (!complete) {
      s.single.discard();
      throw Error(Exit::io, s.spec.pattern + ": " + missing + "; nothing was written");
    }
    if (s.spec.format == FrameFormat::npy && !s.single_started)
      s.single.write(npy_header(Precision::f32, s.n_frames, s.n_vertices, s.dim));
    if (s.spec.format == FrameFormat::usda) s.single.write(detail::usda_footer());
    if (s.spec.format == FrameFormat::glb) s.single.write(s.glb->bytes());
    s.single.commit(s.spec.pattern);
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
