// Writing frames: output naming, and FrameWriter, which never leaves a finished-looking file that is incomplete.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "io/io_anim.hpp"
#include "io/io_internal.hpp"
#include "morphcl/io/io.hpp"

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

/// This process's mark on its temporary files and its claims: the pid and a random number, so that a name is
/// unique to the run even when a pid is reused.
const std::string& run_token() {
  static const std::string token = [] {
    std::uint64_t mix = static_cast<std::uint64_t>(getpid()) * 0x9E3779B97F4A7C15ull;
    std::FILE* random = std::fopen("/dev/urandom", "rb");
    std::uint32_t bits = 0;
    if (random) {
      if (std::fread(&bits, sizeof bits, 1, random) != 1) bits = 0;
      std::fclose(random);
    }
    mix ^= static_cast<std::uint64_t>(std::time(nullptr)) ^ bits;
    char text[48];
    std::snprintf(text, sizeof text, "%ld-%08x", static_cast<long>(getpid()), static_cast<unsigned>(mix ^ (mix >> 32)));
    return std::string(text);
  }();
  return token;
}

/// The temporary name of `final_path` for the run with `token`.
std::string part_name(const std::string& final_path, const std::string& token) {
  return final_path + ".part-" + token;
}

/// A file being written; removed again unless it was committed under its final name.
class OutFile {
 public:
  OutFile() = default;
  OutFile(const OutFile&) = delete;
  OutFile& operator=(const OutFile&) = delete;
  ~OutFile() { discard(); }

  /// Creates `path`, which must not exist yet (O_EXCL): a temporary name is never shared with another run.
  void create(const std::string& path) {
    discard();
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0) throw Error(Exit::cant_create, "cannot create " + path + ": " + std::strerror(errno));
    file_ = fdopen(fd, "wb");
    if (!file_) {
      const int saved_errno = errno;
      ::close(fd);
      std::remove(path.c_str());
      throw Error(Exit::cant_create, "cannot create " + path + ": " + std::strerror(saved_errno));
    }
    path_ = path;
  }
  bool is_open() const { return file_ != nullptr; }
  const std::string& path() const { return path_; }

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
      const std::string from = path_;
      discard();
      throw Error(Exit::cant_create,
                  "cannot rename " + from + " to " + final_path + ": " + std::strerror(saved_errno));
    }
    path_.clear();
  }

  /// Opens `path` to write over it: from scratch (truncated), or keeping its first `keep` bytes and appending.
  void open_existing(const std::string& path, bool keep_some, std::uint64_t keep) {
    discard();
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | (keep_some ? 0 : O_TRUNC), 0666);
    if (fd < 0) throw Error(Exit::cant_create, "cannot create " + path + ": " + std::strerror(errno));
    if ((keep_some && ftruncate(fd, static_cast<off_t>(keep)) != 0) ||
        lseek(fd, 0, SEEK_END) < 0 || !(file_ = fdopen(fd, "wb"))) {
      const int saved_errno = errno;
      ::close(fd);
      throw Error(Exit::cant_create, "cannot open " + path + " to continue it: " + std::strerror(saved_errno));
    }
    path_ = path;
  }

  /// Closes the file, errors ignored, and leaves it where it is (a resumable file kept after an interruption).
  void keep() noexcept {
    if (file_) std::fclose(file_);
    file_ = nullptr;
    path_.clear();
  }

  /// Stops owning the (closed) file: it stays under its temporary name.
  std::string release_name() {
    close();
    std::string name = path_;
    path_.clear();
    return name;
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

/// The claim of one run on one output: a lock file beside it, `<dir>/.<name>.lock`, held with flock(2) for as
/// long as the run writes. The kernel drops the lock when the process ends however it ends (kill -9 too), so a
/// claim file whose lock can be taken was left by a run that no longer runs: stale. The file records the holder's
/// token (pid-random) so that its successor can remove the temporaries it left.
class OutputClaim {
 public:
  OutputClaim() = default;
  OutputClaim(const OutputClaim&) = delete;
  OutputClaim& operator=(const OutputClaim&) = delete;
  ~OutputClaim() { release(); }

  /// Takes the claim on `output` (a single file's path or a sequence's pattern) or throws Error(cant_create)
  /// naming the run that holds it. Returns the token of a stale claim it took over ("" if there was none).
  std::string take(const std::string& output) {
    const std::filesystem::path target(output);
    const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
    path_ = (dir / ("." + target.filename().string() + ".lock")).string();
    for (int attempt = 0; attempt < 100; ++attempt) {
      fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
      if (fd_ < 0) {
        const int saved_errno = errno;
        path_.clear();
        throw Error(Exit::cant_create, "cannot create the lock file " + (dir / ("." + target.filename().string() +
                                       ".lock")).string() + " for " + output + ": " + std::strerror(saved_errno));
      }
      if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
        const int saved_errno = errno;
        const std::string holder = read_all();
        ::close(fd_);
        fd_ = -1;
        const std::string lock = path_;
        path_.clear();
        if (saved_errno == EWOULDBLOCK) {
          const std::string pid = holder.substr(0, holder.find('-'));
          throw Error(Exit::cant_create, output + " is being written by another morphcl run (pid " +
                                             (pid.empty() ? std::string("unknown") : pid) + ", lock file " + lock +
                                             "): wait for it to end, or write elsewhere");
        }
        throw Error(Exit::cant_create, "cannot lock " + lock + ": " + std::strerror(saved_errno));
      }
      // The previous holder may have removed the file between our open and our lock: then lock the new one.
      struct stat held {}, named {};
      if (fstat(fd_, &held) == 0 && stat(path_.c_str(), &named) == 0 && held.st_ino == named.st_ino &&
          held.st_dev == named.st_dev) {
        const std::string stale = read_all();
        const std::string mine = run_token() + "\n";
        if (ftruncate(fd_, 0) != 0 || pwrite(fd_, mine.data(), mine.size(), 0) != static_cast<ssize_t>(mine.size())) {
          const int saved_errno = errno;
          release();
          throw Error(Exit::cant_create, "cannot write the lock file for " + output + ": " + std::strerror(saved_errno));
        }
        return stale.substr(0, stale.find('\n'));
      }
      ::close(fd_);
      fd_ = -1;
    }
    throw Error(Exit::cant_create, "cannot take the lock file " + path_ + " for " + output);
  }

  /// Removes the lock file (still holding the lock, so no other run can have taken it) and drops the lock.
  void release() noexcept {
    if (fd_ < 0) return;
    ::unlink(path_.c_str());
    ::close(fd_);
    fd_ = -1;
    path_.clear();
  }

 private:
  std::string read_all() const {
    std::string text;
    char buffer[256];
    ssize_t got = 0;
    off_t at = 0;
    while ((got = pread(fd_, buffer, sizeof buffer, at)) > 0 && text.size() < 4096) {
      text.append(buffer, static_cast<std::size_t>(got));
      at += got;
    }
    return text;
  }

  int fd_ = -1;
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

std::string create_temporary(const std::string& final_path) {
  const std::string part = part_name(final_path, run_token());
  OutFile file;
  file.create(part);
  file.close();
  return file.release_name();
}

bool is_resumable(FrameFormat format) {
  return format == FrameFormat::pc2 || format == FrameFormat::npy || format == FrameFormat::mdd;
}

ResumeState find_resumable(const OutputSpec& spec, const Shape& topology, int n_frames, Precision precision) {
  ResumeState state;
  const std::string partial = spec.pattern + ".partial";
  std::error_code ec;
  if (!is_resumable(spec.format) || !std::filesystem::is_regular_file(partial, ec)) return state;
  state.found = true;
  std::string key;
  {
    std::FILE* file = std::fopen((partial + ".key").c_str(), "rb");
    char line[256] = {0};
    if (file) {
      if (std::fgets(line, sizeof line, file)) key = line;
      std::fclose(file);
    }
    while (!key.empty() && (key.back() == '\n' || key.back() == '\r')) key.pop_back();
  }
  if (key.empty()) {
    state.problem = "its key file " + partial + ".key is missing";
    return state;
  }
  if (key != spec.resume_key) {
    state.problem = "it was written by a run with other inputs or options";
    return state;
  }
  const std::uint64_t size = std::filesystem::file_size(partial, ec);
  const auto n_vertices = static_cast<std::uint64_t>(topology.n_vertices());
  std::string expected;
  if (spec.format == FrameFormat::pc2) {
    // Magic, version and points, then (after the start frame and rate, which depend on the selection) samples.
    expected = detail::pc2_header(topology.n_vertices(), n_frames, 0, 1);
    state.header_bytes = 32;
    state.frame_bytes = 12 * n_vertices;
  } else if (spec.format == FrameFormat::mdd) {
    expected = detail::mdd_header(topology.n_vertices(), std::vector<double>(static_cast<std::size_t>(n_frames), 0.0))
                   .substr(0, 8);  // frames, points
    state.header_bytes = 8 + 4 * static_cast<std::uint64_t>(n_frames);
    state.frame_bytes = 12 * n_vertices;
  } else {
    expected = npy_header(precision, n_frames, topology.n_vertices(), topology.dim());
    state.header_bytes = expected.size();
    state.frame_bytes = n_vertices * static_cast<std::uint64_t>(topology.dim()) *
                        (precision == Precision::f32 ? sizeof(float) : sizeof(double));
  }
  std::string head(expected.size(), '\0');
  {
    std::FILE* file = std::fopen(partial.c_str(), "rb");
    const bool read = file && std::fread(&head[0], 1, head.size(), file) == head.size();
    if (file) std::fclose(file);
    if (!read || size < state.header_bytes) {
      state.problem = "its header is incomplete";
      return state;
    }
  }
  if (spec.format == FrameFormat::pc2) {
    head.replace(20, 8, expected, 20, 8);  // start frame and sample rate: not compared
  }
  if (head != expected) {
    state.problem = "its header is not that of this run (frame count, vertex count or precision differ)";
    return state;
  }
  const std::uint64_t complete = state.frame_bytes ? (size - state.header_bytes) / state.frame_bytes : 0;
  state.frames = static_cast<int>(std::min<std::uint64_t>(complete, static_cast<std::uint64_t>(n_frames)));
  return state;
}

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
                            const Shape& first_shape, int n_frames, bool create_folder) {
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
    spec.folder = output;
    if (create_folder) create_output_folder(spec);
    const std::filesystem::path dir(output);
    const std::string file = is_single_file(spec.format) ? name + "." + extension_of(spec.format)
                                                         : name + "." + number + "." + extension_of(spec.format);
    spec.pattern = (dir / file).string();
  }
  return spec;
}

void create_output_folder(const OutputSpec& spec) {
  if (!spec.folder.empty()) make_directory(spec.folder);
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
  OutputSpec spec;
  Eigen::MatrixXi faces;
  int n_vertices = 0;
  int dim = 3;
  int n_frames = 0;
  int next_frame = 0;
  bool finished = false;
  std::vector<std::string> written;  ///< frames renamed into place, in order
  OutputClaim claim;             ///< held from the constructor until the writer is destroyed
  OutFile single;                ///< the file of a single-file format
  bool single_started = false;   ///< its header is written (NPY's waits for the first block's precision)
  bool resumable = false;        ///< the single file is <pattern>.partial, kept when the writer ends early
  bool header_present = false;   ///< resumed: the .partial file's header is already written
  Precision single_precision = Precision::f32;
  std::unique_ptr<detail::GlbBuilder> glb;
  std::string ply_faces;         ///< the face element of every PLY frame, made by the first one

  ~State() {
    if (resumable && !finished) single.keep();
  }

  /// Removes the temporaries that a run with `token` (which no longer runs) left among this writer's outputs.
  void remove_stale_parts(const std::string& token) const {
    if (token.empty() || token == run_token()) return;
    if (is_single_file(spec.format)) {
      std::remove(part_name(spec.pattern, token).c_str());
      return;
    }
    for (int k = 0; k < n_frames; ++k) std::remove(part_name(frame_path(spec, global(k)), token).c_str());
  }

  [[noreturn]] static void misuse(const std::string& what) { throw Error(Exit::software, "FrameWriter: " + what); }

  /// The global (0-based) frame of the writer's k-th frame.
  int global(int k) const { return spec.frames.empty() ? k : spec.frames[static_cast<std::size_t>(k)]; }

  void write_frame_file(const FrameBlock& block, int f) {
    const int frame = global(block.first_frame + f);
    const std::string final_path = frame_path(spec, frame);
    const Precision precision = block.precision();
    OutFile out;
    out.create(part_name(final_path, run_token()));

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
    // Final at once: an interrupted run keeps every frame it finished, and --no-overwrite continues from there.
    out.commit(final_path);
    written.push_back(final_path);
  }

  /// The header of a single file, where it does not depend on the blocks.
  void start_single() {
    const int first = n_frames > 0 ? global(0) : 0;
    switch (spec.format) {
      case FrameFormat::pc2: {
        if (header_present) break;
        // Blender reads start_frame and sample_rate: evenly spaced frames keep their spacing, others get 1.
        int step = n_frames > 1 ? global(1) - global(0) : 1;
        for (int k = 2; k < n_frames; ++k)
          if (global(k) - global(k - 1) != step) step = 1;
        single.write(detail::pc2_header(n_vertices, n_frames, first + 1, step));
        single_started = true;
        break;
      }
      case FrameFormat::mdd: {
        if (header_present) break;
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
        if (!header_present) single.write(npy_header(single_precision, n_frames, n_vertices, dim));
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
  // One run per output at a time: a second run stops here, before writing anything.
  state->remove_stale_parts(state->claim.take(state->spec.pattern));
  if (is_single_file(state->spec.format) && is_resumable(state->spec.format) && !state->spec.resume_key.empty()) {
    State& st = *state;
    const int keep = st.spec.resume_frames;
    if (keep < 0 || keep > n_frames) State::misuse("resume_frames outside the run");
    const std::string partial = st.spec.pattern + ".partial";
    st.resumable = true;
    st.header_present = keep > 0;
    const std::uint64_t frame_bytes = st.spec.format == FrameFormat::npy
                                          ? 0  // NPY: from the header's length, read below
                                          : 12ull * static_cast<std::uint64_t>(st.n_vertices);
    std::uint64_t header = 0;
    if (st.spec.format == FrameFormat::pc2) header = 32;
    if (st.spec.format == FrameFormat::mdd) header = 8 + 4ull * static_cast<std::uint64_t>(n_frames);
    std::uint64_t per_frame = frame_bytes;
    if (st.spec.format == FrameFormat::npy && keep > 0) {
      const ResumeState found = find_resumable(st.spec, topology, n_frames, st.spec.resume_precision);
      if (!found.problem.empty() || found.frames < keep)
        throw Error(Exit::data, partial + ": cannot continue it: " +
                                    (found.problem.empty() ? std::string("it holds fewer frames") : found.problem));
      header = found.header_bytes;
      per_frame = found.frame_bytes;
    }
    st.single.open_existing(partial, keep > 0, header + per_frame * static_cast<std::uint64_t>(keep));
    if (keep > 0) {
      st.single_started = st.spec.format != FrameFormat::npy;
      st.next_frame = keep;
    } else {
      // The key goes beside the file: a later run continues only a file of the same inputs and options.
      const std::string key_path = partial + ".key";
      std::FILE* key = std::fopen(key_path.c_str(), "wb");
      if (!key || std::fputs((st.spec.resume_key + "\n").c_str(), key) < 0 || std::fclose(key) != 0)
        throw Error(Exit::cant_create, "cannot write " + key_path + ": " + std::strerror(errno));
    }
    st.start_single();
  } else if (is_single_file(state->spec.format)) {
    state->single.create(part_name(state->spec.pattern, run_token()));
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
  const auto check_stop = [&] {
    if (s.spec.stop && s.spec.stop()) throw StopRequested();
  };
  if (is_single_file(s.spec.format)) {
    check_stop();
    s.append_single(block);
  } else {
    for (int f = 0; f < block.n_frames; ++f) {
      check_stop();
      s.write_frame_file(block, f);
      ++s.next_frame;
    }
    return;
  }
  s.next_frame += block.n_frames;
}

std::vector<std::string> FrameWriter::finish() {
  State& s = *state_;
  if (s.finished) return s.written;
  s.finished = true;
  // The claim ends with finish(), once the output is in place (or is known incomplete).
  struct Release {
    OutputClaim& claim;
    ~Release() { claim.release(); }
  } release{s.claim};
  const bool complete = s.next_frame == s.n_frames;
  const std::string missing =
      "only " + std::to_string(s.next_frame) + " of " + std::to_string(s.n_frames) + " frames were computed";

  if (is_single_file(s.spec.format)) {
    if (!complete) {
      if (s.resumable) {
        s.single.keep();
        throw Error(Exit::io, s.spec.pattern + ": " + missing + "; they are kept in " + s.spec.pattern +
                                  ".partial, which --resume continues");
      }
      s.single.discard();
      throw Error(Exit::io, s.spec.pattern + ": " + missing + "; nothing was written");
    }
    if (s.spec.format == FrameFormat::npy && !s.single_started && !s.header_present)
      s.single.write(npy_header(Precision::f32, s.n_frames, s.n_vertices, s.dim));
    if (s.spec.format == FrameFormat::usda) s.single.write(detail::usda_footer());
    if (s.spec.format == FrameFormat::glb) s.single.write(s.glb->bytes());
    s.single.commit(s.spec.pattern);
    if (s.resumable) std::remove((s.spec.pattern + ".partial.key").c_str());
    s.written.push_back(s.spec.pattern);
    return s.written;
  }

  if (!complete) {
    throw Error(Exit::io, missing + ": the first " + std::to_string(s.written.size()) +
                              " frames were written, the others are missing");
  }
  return s.written;
}

}  // namespace morphcl
