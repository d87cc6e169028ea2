// Where frames go: the formats' names and extensions, output specs and frame file names, --frames selections, and
// what a resumable output's .partial file holds.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "io/format_writer.hpp"
#include "io/parse.hpp"
#include "io/point_cache.hpp"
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
  } else if (ext == "vtu") {
    format = FrameFormat::vtu;
  } else if (ext == "msh") {
    format = FrameFormat::msh;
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

std::string make_directory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir)) {
    const std::string why = ec ? ec.message() : std::string("it exists and is not a directory");
    throw Error(Exit::cant_create, "cannot create directory " + dir + ": " + why);
  }
  return dir;
}

}  // namespace

namespace detail {

void check_shape_format(const Shape& shape, FrameFormat format) {
  const std::string source = shape.source.empty() ? std::string("the shape") : shape.source;
  const bool mesh_format = format == FrameFormat::obj || format == FrameFormat::ply || format == FrameFormat::off ||
                           format == FrameFormat::glb;
  const bool polygon_format = format == FrameFormat::polygon || format == FrameFormat::svg;
  if (shape.is_tet_mesh()) {
    // Points alone, the surface (usda), or the tetrahedra themselves (vtu, msh).
    const bool tet_format = format == FrameFormat::vtu || format == FrameFormat::msh || format == FrameFormat::npy ||
                            format == FrameFormat::pc2 || format == FrameFormat::mdd || format == FrameFormat::usda;
    if (!tet_format)
      throw Error(Exit::usage, source + " is a tetrahedral mesh (" + std::to_string(shape.n_tets()) +
                                   " tetrahedra, no faces): it cannot be written as " + extension_of(format) +
                                   " (use vtu, msh, npy, pc2, mdd or usda)");
    return;
  }
  if (format == FrameFormat::msh) {
    const std::string what = shape.is_skeleton() ? " is a skeleton" : shape.is_polygon() ? " is a 2-D polygon" : " is a triangle mesh";
    throw Error(Exit::usage, source + what + ": msh frames hold tetrahedral meshes only (" +
                                 (shape.is_skeleton()  ? "use obj, npy, pc2 or mdd)"
                                  : shape.is_polygon() ? "use txt, svg, npy, pc2, mdd or usda)"
                                                       : "use obj, ply, off, vtu, npy, pc2, mdd, glb or usda)"));
  }
  if (shape.is_skeleton()) {
    // Points and segments: the formats that hold points alone, and OBJ with 'l' lines.
    const bool points = format == FrameFormat::obj || format == FrameFormat::npy || format == FrameFormat::pc2 ||
                        format == FrameFormat::mdd;
    if (!points)
      throw Error(Exit::usage, source + " is a skeleton (" + std::to_string(shape.n_segments()) +
                                   " segments, no faces): it cannot be written as " + extension_of(format) +
                                   " (use obj, npy, pc2 or mdd)");
    return;
  }
  if (shape.is_polygon() && (mesh_format || format == FrameFormat::vtu)) {
    throw Error(Exit::usage, source + " is a 2-D polygon: it cannot be written as " + extension_of(format) +
                                 " (use txt, svg, npy, pc2, mdd or usda)");
  }
  if (!shape.is_polygon() && polygon_format) {
    throw Error(Exit::usage, source + " is a mesh: it cannot be written as " + extension_of(format) +
                                 " (use obj, ply, off, vtu, npy, pc2, mdd, glb or usda)");
  }
}

}  // namespace detail

using detail::check_shape_format;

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
    expected = detail::npy_header(precision, n_frames, topology.n_vertices(), topology.dim());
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
              "unknown frame format '" + name + "': expected obj, ply, off, txt, svg, npy, pc2, mdd, glb, usda, vtu or msh");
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
    case FrameFormat::vtu: return "vtu";
    case FrameFormat::msh: return "msh";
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
    spec.format = has_implied                  ? implied
                  : first_shape.is_tet_mesh() ? FrameFormat::vtu
                  : first_shape.is_polygon()  ? FrameFormat::polygon
                                              : FrameFormat::obj;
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

}  // namespace morphcl
