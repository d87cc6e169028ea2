// Reading shapes, masks and weights. Every format goes through a strict pass of our own, so that malformed
// input is reported with the file, the line (or byte offset) and what was expected instead of becoming zeros.
#include <tiny_obj_loader.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <filesystem>
#include "io/io_internal.hpp"

#include "morphcl/io/io.hpp"

namespace morphcl::detail {

std::string read_file(const std::string& path) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) throw Error(Exit::no_input, "cannot open " + path + ": " + std::strerror(errno));
  std::string data;
  char buffer[1 << 16];
  for (;;) {
    const std::size_t n = std::fread(buffer, 1, sizeof buffer, file);
    data.append(buffer, n);
    if (n < sizeof buffer) break;
  }
  const bool failed = std::ferror(file) != 0;
  const int saved_errno = errno;
  std::fclose(file);
  if (failed) throw Error(Exit::no_input, "cannot read " + path + ": " + std::strerror(saved_errno));
  return data;
}

}  // namespace morphcl::detail

namespace morphcl {
namespace {

using detail::read_file;


[[noreturn]] void fail_at(const std::string& path, long line, const std::string& what) {
  throw Error(Exit::data, at_line(path, line, what));
}

[[noreturn]] void fail_in(const std::string& path, const std::string& what) {
  throw Error(Exit::data, path + ": " + what);
}

[[noreturn]] void fail_at_byte(const std::string& path, std::size_t byte, const std::string& what) {
  throw Error(Exit::data, path + ": byte " + std::to_string(byte) + ": " + what);
}

/// A token as it appears in messages: quoted, cut short, with unprintable bytes escaped.
std::string quote_token(std::string_view token) {
  constexpr std::size_t limit = 40;
  std::string out = "'";
  for (std::size_t i = 0; i < token.size() && i < limit; ++i) {
    const auto c = static_cast<unsigned char>(token[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", static_cast<unsigned>(c));
      out += hex;
    }
  }
  if (token.size() > limit) out += "...";
  return out + "'";
}

bool is_blank(std::string_view text) { return text.find_first_not_of(" \t\r\n") == std::string_view::npos; }

/// Lines split at "\n", "\r\n" or a lone "\r", the way tinyobjloader splits them, so line numbers agree.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text, long first_line = 1) : text_(text), number_(first_line - 1) {}

  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    std::size_t end = pos_;
    while (end < text_.size() && text_[end] != '\n' && text_[end] != '\r') ++end;
    line = text_.substr(pos_, end - pos_);
    if (end < text_.size()) end += (text_[end] == '\r' && end + 1 < text_.size() && text_[end + 1] == '\n') ? 2 : 1;
    pos_ = end;
    ++number_;
    return true;
  }
  long number() const { return number_; }
  std::size_t offset() const { return pos_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  long number_;
};

void split(std::string_view line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
}

std::string_view strip_comment(std::string_view line) { return line.substr(0, line.find('#')); }

/// The next line with content (comments removed) as tokens; false at the end of the text.
bool next_tokens(LineCursor& lines, std::vector<std::string_view>& tokens) {
  std::string_view line;
  while (lines.next(line)) {
    split(strip_comment(line), tokens);
    if (!tokens.empty()) return true;
  }
  tokens.clear();
  return false;
}

enum class Parsed { ok, malformed, not_finite, out_of_range };

/// A decimal number, the whole token, independent of the C locale; a leading '+' is allowed.
Parsed parse_double(std::string_view token, double& value) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-' && token[1] != '+') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  const auto result = std::from_chars(token.data(), end, value);
  if (result.ec == std::errc::result_out_of_range && result.ptr == end) return Parsed::out_of_range;
  if (result.ec != std::errc() || result.ptr != end) return Parsed::malformed;
  if (!std::isfinite(value)) return Parsed::not_finite;
  return Parsed::ok;
}

std::string number_problem(Parsed parsed, std::string_view token, const std::string& what) {
  switch (parsed) {
    case Parsed::not_finite: return "expected a finite number for " + what + ", found " + quote_token(token);
    case Parsed::out_of_range:
      return "expected a finite number for " + what + ", found " + quote_token(token) + " (out of range)";
    default: return "expected a number for " + what + ", found " + quote_token(token);
  }
}

double number_at(const std::string& path, long line, std::string_view token, const std::string& what) {
  double value = 0.0;
  const Parsed parsed = parse_double(token, value);
  if (parsed != Parsed::ok) fail_at(path, line, number_problem(parsed, token, what));
  return value;
}

bool parse_integer(std::string_view token, long long& value) {
  const char* end = token.data() + token.size();
  const auto result = std::from_chars(token.data(), end, value);
  return result.ec == std::errc() && result.ptr == end;
}

long long integer_at(const std::string& path, long line, std::string_view token, const std::string& what,
                     long long lowest, long long highest) {
  long long value = 0;
  if (!parse_integer(token, value))
    fail_at(path, line, "expected an integer for " + what + ", found " + quote_token(token));
  if (value < lowest || value > highest) {
    fail_at(path, line,
            what + " " + quote_token(token) + " is out of range " + std::to_string(lowest) + ".." +
                std::to_string(highest));
  }
  return value;
}

constexpr long long max_count = std::numeric_limits<int>::max();

void append_fan(std::vector<int>& triangles, const int* corners, std::size_t n) {
  for (std::size_t k = 1; k + 1 < n; ++k) {
    triangles.push_back(corners[0]);
    triangles.push_back(corners[k]);
    triangles.push_back(corners[k + 1]);
  }
}

Shape make_shape(const std::string& path, const std::vector<double>& coords, int dim,
                 const std::vector<int>& triangles) {
  Shape shape;
  const auto n_vertices = static_cast<Eigen::Index>(coords.size() / dim);
  shape.V.resize(n_vertices, dim);
  for (Eigen::Index i = 0; i < n_vertices; ++i) {
    for (int c = 0; c < dim; ++c) shape.V(i, c) = coords[static_cast<std::size_t>(i) * dim + c];
  }
  const auto n_triangles = static_cast<Eigen::Index>(triangles.size() / 3);
  shape.F.resize(n_triangles, 3);
  for (Eigen::Index t = 0; t < n_triangles; ++t) {
    for (int c = 0; c < 3; ++c) shape.F(t, c) = triangles[static_cast<std::size_t>(t) * 3 + c];
  }
  shape.source = path;
  return shape;
}

[[noreturn]] void fail_no_vertices(const std::string& path, const std::string& text, const std::string& hint) {
  if (is_blank(text)) fail_in(path, "the file is empty");
  fail_in(path, "no vertices (" + hint + ")");
}

[[noreturn]] void fail_no_faces(const std::string& path, const std::string& hint) {
  fail_in(path, "no faces: a mesh needs at least one face (" + hint + "); a 2-D polygon belongs in a .txt or .xy file");
}

// ---------------------------------------------------------------------------------------------------- OBJ

/// One "f" corner: "v", "v/vt", "v//vn" or "v/vt/vn", every given index a non-zero integer.
bool parse_obj_corner(std::string_view token, long long& vertex) {
  std::string_view parts[3];
  std::size_t n_parts = 0;
  std::size_t start = 0;
  for (;;) {
    if (n_parts == 3) return false;
    const std::size_t slash = token.find('/', start);
    parts[n_parts++] = token.substr(start, slash == std::string_view::npos ? std::string_view::npos : slash - start);
    if (slash == std::string_view::npos) break;
    start = slash + 1;
  }
  long long index = 0;
  for (std::size_t k = 0; k < n_parts; ++k) {
    const bool may_be_empty = (k == 1 && n_parts == 3);
    if (parts[k].empty() && may_be_empty) continue;
    if (!parse_integer(parts[k], index) || index == 0) return false;
    if (k == 0) vertex = index;
  }
  return true;
}

std::string face_text(const int* corners, std::size_t n) {
  std::string out = "(";
  for (std::size_t k = 0; k < n; ++k) out += (k ? " " : "") + std::to_string(corners[k]);
  return out + ")";
}

}  // namespace

Shape read_obj(const std::string& path) {
  std::string text = read_file(path);
  std::vector<std::string_view> tokens;
  std::string_view line;

  // Positive indices may refer to vertices defined further down, so the vertex count is needed first.
  // Vertex weights ('vw' lines, not used here) are blanked out, in place: tinyobjloader converts a joint id to int
  // without a range check, undefined behaviour for an id beyond int's range.
  long long total_vertices = 0;
  for (LineCursor lines(text); lines.next(line);) {
    split(line, tokens);
    if (!tokens.empty() && tokens[0] == "v") ++total_vertices;
    if (!tokens.empty() && tokens[0] == "vw")
      std::fill_n(&text[static_cast<std::size_t>(line.data() - text.data())], line.size(), ' ');
  }

  std::vector<double> coords;
  std::vector<int> corners;        // every face's corners, 0-based, in file order
  std::vector<int> corner_counts;  // corners of each face
  long long defined = 0;
  LineCursor lines(text);
  while (lines.next(line)) {
    split(line, tokens);
    if (tokens.empty()) continue;
    if (tokens[0] == "v") {
      const std::size_t n = tokens.size() - 1;
      if (n != 3 && n != 4 && n != 6 && n != 7) {
        fail_at(path, lines.number(),
                "expected 3 numbers after 'v' (x y z, optionally w or r g b), found " + std::to_string(n));
      }
      for (std::size_t k = 1; k <= n; ++k) {
        static const char* const names[] = {"x", "y", "z"};
        const std::string what = k <= 3 ? std::string("vertex ") + names[k - 1] : "a vertex's w or colour";
        const double value = number_at(path, lines.number(), tokens[k], what);
        if (k <= 3) coords.push_back(value);
      }
      ++defined;
    } else if (tokens[0] == "f") {
      const std::size_t n = tokens.size() - 1;
      if (n < 3) fail_at(path, lines.number(), "expected at least 3 corners after 'f', found " + std::to_string(n));
      for (std::size_t k = 1; k <= n; ++k) {
        long long index = 0;
        if (!parse_obj_corner(tokens[k], index)) {
          fail_at(
              path, lines.number(),
              "expected a face corner like 7, 7/2, 7//3 or 7/2/3 (non-zero indices), found " + quote_token(tokens[k]));
        }
        const long long resolved = index > 0 ? index - 1 : defined + index;
        if (index > 0 && resolved >= total_vertices) {
          fail_at(path, lines.number(),
                  "vertex index " + std::to_string(index) + " is out of range: the file has " +
                      std::to_string(total_vertices) + " vertices");
        }
        if (index < 0 && resolved < 0) {
          fail_at(path, lines.number(),
                  "relative vertex index " + std::to_string(index) + " is out of range: " + std::to_string(defined) +
                      " vertices are defined before this line");
        }
        corners.push_back(static_cast<int>(resolved));
      }
      corner_counts.push_back(static_cast<int>(n));
    }
  }
  if (defined == 0) fail_no_vertices(path, text, "expected 'v x y z' lines");
  if (defined > max_count) fail_in(path, "too many vertices");
  if (corner_counts.empty()) fail_no_faces(path, "'f' lines");

  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warnings;
  std::string errors;
  std::istringstream stream(text);
  if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warnings, &errors, &stream, nullptr, false, false)) {
    while (!errors.empty() && (errors.back() == '\n' || errors.back() == '.')) errors.pop_back();
    fail_in(path, errors.empty() ? std::string("tinyobjloader failed") : errors);
  }

  // tinyobjloader gives the faces; they must be exactly those our pass found, or one of the two misread the file.
  const auto mismatch = [&](const std::string& what) {
    throw Error(Exit::software, path + ": tinyobjloader and the validation pass disagree: " + what);
  };
  if (attrib.vertices.size() != coords.size()) {
    mismatch(std::to_string(attrib.vertices.size() / 3) + " vertices, expected " + std::to_string(defined));
  }
  std::vector<int> triangles;
  std::size_t face = 0;
  std::size_t corner = 0;
  std::vector<int> loaded;
  for (const tinyobj::shape_t& shape : shapes) {
    std::size_t offset = 0;
    for (const unsigned int count : shape.mesh.num_face_vertices) {
      if (offset + count > shape.mesh.indices.size()) mismatch("face " + std::to_string(face) + " is cut short");
      loaded.clear();
      for (std::size_t k = 0; k < count; ++k) loaded.push_back(shape.mesh.indices[offset + k].vertex_index);
      offset += count;
      if (face >= corner_counts.size() || count != static_cast<unsigned>(corner_counts[face]) ||
          !std::equal(loaded.begin(), loaded.end(), corners.begin() + static_cast<std::ptrdiff_t>(corner))) {
        mismatch("face " + std::to_string(face) + " read as " + face_text(loaded.data(), loaded.size()));
      }
      append_fan(triangles, loaded.data(), loaded.size());
      corner += count;
      ++face;
    }
  }
  if (face != corner_counts.size())
    mismatch(std::to_string(face) + " faces, expected " + std::to_string(corner_counts.size()));

  // tinyobjloader's number parser is not correctly rounded, so coordinates come from our from_chars pass.
  return make_shape(path, coords, 3, triangles);
}

// ---------------------------------------------------------------------------------------------------- OFF

Shape read_off(const std::string& path) {
  const std::string text = read_file(path);
  LineCursor lines(text);
  std::vector<std::string_view> tokens;
  if (!next_tokens(lines, tokens)) {
    if (is_blank(text)) fail_in(path, "the file is empty");
    fail_in(path, "no counts line: expected 'OFF' and the counts 'nV nF nE'");
  }

  std::size_t first = 0;
  if (tokens[0] == "OFF") {
    if (tokens.size() == 1) {
      if (!next_tokens(lines, tokens)) {
        fail_at(path, lines.number(), "the file ends after the OFF header, expected the counts 'nV nF nE'");
      }
    } else {
      first = 1;
    }
  } else {
    long long ignored = 0;
    if (!parse_integer(tokens[0], ignored)) {
      fail_at(path, lines.number(), "expected 'OFF' or the counts 'nV nF nE', found " + quote_token(tokens[0]));
    }
  }
  if (tokens.size() - first != 3) {
    fail_at(path, lines.number(),
            "expected the 3 counts 'nV nF nE', found " + std::to_string(tokens.size() - first) + " values");
  }
  const long counts_line = lines.number();
  const long long n_vertices = integer_at(path, counts_line, tokens[first], "the vertex count", 0, max_count);
  const long long n_faces = integer_at(path, counts_line, tokens[first + 1], "the face count", 0, max_count);
  integer_at(path, counts_line, tokens[first + 2], "the edge count", 0, std::numeric_limits<long long>::max());
  if (n_vertices == 0) fail_at(path, counts_line, "no vertices: the vertex count is 0");
  if (n_faces == 0) fail_no_faces(path, "the face count is 0");

  std::vector<double> coords;
  coords.reserve(std::min<std::size_t>(static_cast<std::size_t>(n_vertices) * 3, text.size() / 2));
  for (long long i = 0; i < n_vertices; ++i) {
    if (!next_tokens(lines, tokens)) {
      fail_at(path, lines.number(),
              "the file ends after " + std::to_string(i) + " of " + std::to_string(n_vertices) + " vertices");
    }
    const std::string what = "vertex " + std::to_string(i);
    if (tokens.size() != 3) {
      fail_at(path, lines.number(),
              "expected 3 numbers (x y z) for " + what + ", found " + std::to_string(tokens.size()));
    }
    for (const std::string_view token : tokens) coords.push_back(number_at(path, lines.number(), token, what));
  }

  std::vector<int> triangles;
  std::vector<int> corners;
  for (long long f = 0; f < n_faces; ++f) {
    if (!next_tokens(lines, tokens)) {
      fail_at(path, lines.number(),
              "the file ends after " + std::to_string(f) + " of " + std::to_string(n_faces) + " faces");
    }
    const std::string what = "face " + std::to_string(f);
    const long long n = integer_at(path, lines.number(), tokens[0], "the corner count of " + what, 0, max_count);
    if (n < 3) fail_at(path, lines.number(), what + " has " + std::to_string(n) + " corners, expected at least 3");
    if (tokens.size() - 1 < static_cast<std::size_t>(n)) {
      fail_at(path, lines.number(),
              "expected " + std::to_string(n) + " vertex indices for " + what + ", found " +
                  std::to_string(tokens.size() - 1));
    }
    corners.clear();
    for (std::size_t k = 1; k <= static_cast<std::size_t>(n); ++k) {
      long long index = 0;
      if (!parse_integer(tokens[k], index)) {
        fail_at(path, lines.number(), "expected a vertex index for " + what + ", found " + quote_token(tokens[k]));
      }
      if (index < 0 || index >= n_vertices) {
        fail_at(path, lines.number(),
                "vertex index " + std::to_string(index) + " of " + what + " is out of range 0.." +
                    std::to_string(n_vertices - 1));
      }
      corners.push_back(static_cast<int>(index));
    }
    for (std::size_t k = static_cast<std::size_t>(n) + 1; k < tokens.size(); ++k) {
      number_at(path, lines.number(), tokens[k], "the colour of " + what);
    }
    append_fan(triangles, corners.data(), corners.size());
  }
  if (next_tokens(lines, tokens)) {
    fail_at(path, lines.number(),
            "unexpected " + quote_token(tokens[0]) + " after the last face (the counts line says " +
                std::to_string(n_vertices) + " vertices and " + std::to_string(n_faces) + " faces)");
  }
  return make_shape(path, coords, 3, triangles);
}

// ---------------------------------------------------------------------------------------------------- PLY

namespace {

enum class PlyType { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

struct PlyTypeName {
  const char* name;
  const char* alias;
  PlyType type;
};
constexpr PlyTypeName ply_type_names[] = {
    {"char", "int8", PlyType::int8},        {"uchar", "uint8", PlyType::uint8},
    {"short", "int16", PlyType::int16},     {"ushort", "uint16", PlyType::uint16},
    {"int", "int32", PlyType::int32},       {"uint", "uint32", PlyType::uint32},
    {"float", "float32", PlyType::float32}, {"double", "float64", PlyType::float64},
};

bool parse_ply_type(std::string_view name, PlyType& type) {
  for (const PlyTypeName& entry : ply_type_names) {
    if (name == entry.name || name == entry.alias) {
      type = entry.type;
      return true;
    }
  }
  return false;
}

const char* name_of(PlyType type) {
  for (const PlyTypeName& entry : ply_type_names) {
    if (entry.type == type) return entry.alias;
  }
  return "?";
}

std::size_t size_of(PlyType type) {
  switch (type) {
    case PlyType::int8:
    case PlyType::uint8: return 1;
    case PlyType::int16:
    case PlyType::uint16: return 2;
    case PlyType::int32:
    case PlyType::uint32:
    case PlyType::float32: return 4;
    case PlyType::float64: return 8;
  }
  return 0;
}

bool is_integer(PlyType type) { return type != PlyType::float32 && type != PlyType::float64; }

void integer_range(PlyType type, long long& lowest, long long& highest) {
  switch (type) {
    case PlyType::int8:
      lowest = -128;
      highest = 127;
      break;
    case PlyType::uint8:
      lowest = 0;
      highest = 255;
      break;
    case PlyType::int16:
      lowest = -32768;
      highest = 32767;
      break;
    case PlyType::uint16:
      lowest = 0;
      highest = 65535;
      break;
    case PlyType::int32:
      lowest = std::numeric_limits<std::int32_t>::min();
      highest = std::numeric_limits<std::int32_t>::max();
      break;
    default:
      lowest = 0;
      highest = std::numeric_limits<std::uint32_t>::max();
      break;
  }
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::float32;
  bool is_list = false;
  PlyType count_type = PlyType::uint8;
};

struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<PlyProperty> properties;
};

struct PlyHeader {
  bool binary = false;
  std::vector<PlyElement> elements;
  std::size_t data_offset = 0;
  long data_line = 0;
};

PlyHeader parse_ply_header(const std::string& path, std::string_view data) {
  LineCursor lines(data);
  std::string_view line;
  std::vector<std::string_view> tokens;
  if (!lines.next(line)) fail_in(path, "the file is empty");
  split(line, tokens);
  if (tokens.size() != 1 || tokens[0] != "ply") {
    if (is_blank(data)) fail_in(path, "the file is empty");
    fail_at(path, 1, "expected 'ply', found " + quote_token(line));
  }

  PlyHeader header;
  bool have_format = false;
  for (;;) {
    if (!lines.next(line)) fail_in(path, "the header has no 'end_header' line");
    split(line, tokens);
    const long number = lines.number();
    if (tokens.empty() || tokens[0] == "comment" || tokens[0] == "obj_info") continue;
    const std::string_view keyword = tokens[0];
    if (keyword == "end_header") {
      if (tokens.size() != 1) fail_at(path, number, "expected 'end_header' alone, found " + quote_token(line));
      if (!have_format) fail_at(path, number, "the header has no 'format' line");
      break;
    }
    if (keyword == "format") {
      if (have_format) fail_at(path, number, "a second 'format' line");
      if (tokens.size() != 3) fail_at(path, number, "expected 'format TYPE 1.0', found " + quote_token(line));
      if (tokens[1] == "binary_big_endian")
        fail_at(path, number, "unsupported: binary_big_endian (use ascii or binary_little_endian)");
      if (tokens[1] != "ascii" && tokens[1] != "binary_little_endian") {
        fail_at(path, number, "expected format ascii or binary_little_endian, found " + quote_token(tokens[1]));
      }
      if (tokens[2] != "1.0")
        fail_at(path, number, "unsupported PLY version " + quote_token(tokens[2]) + ", expected 1.0");
      header.binary = tokens[1] == "binary_little_endian";
      have_format = true;
    } else if (keyword == "element") {
      if (tokens.size() != 3) fail_at(path, number, "expected 'element NAME COUNT', found " + quote_token(line));
      PlyElement element;
      element.name = std::string(tokens[1]);
      for (const PlyElement& other : header.elements) {
        if (other.name == element.name) fail_at(path, number, "a second element " + quote_token(tokens[1]));
      }
      element.count = integer_at(path, number, tokens[2], "the count of element " + element.name, 0,
                                 std::numeric_limits<long long>::max() / 2);
      header.elements.push_back(std::move(element));
    } else if (keyword == "property") {
      if (header.elements.empty()) fail_at(path, number, "a property before any 'element' line");
      PlyProperty property;
      std::string_view type_name;
      if (tokens.size() == 5 && tokens[1] == "list") {
        property.is_list = true;
        if (!parse_ply_type(tokens[2], property.count_type)) {
          fail_at(path, number, "expected a PLY type for the list count, found " + quote_token(tokens[2]));
        }
        if (!is_integer(property.count_type)) {
          fail_at(path, number, "the count type of a list must be an integer type, found " + quote_token(tokens[2]));
        }
        type_name = tokens[3];
        property.name = std::string(tokens[4]);
      } else if (tokens.size() == 3 && tokens[1] != "list") {
        type_name = tokens[1];
        property.name = std::string(tokens[2]);
      } else {
        fail_at(path, number,
                "expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME', found " + quote_token(line));
      }
      if (!parse_ply_type(type_name, property.type)) {
        fail_at(path, number,
                "expected a PLY type (char uchar short ushort int uint float double, or int8 ... float64), found " +
                    quote_token(type_name));
      }
      PlyElement& element = header.elements.back();
      for (const PlyProperty& other : element.properties) {
        if (other.name == property.name) fail_at(path, number, "a second property " + quote_token(property.name));
      }
      element.properties.push_back(std::move(property));
    } else {
      fail_at(path, number,
              "expected comment, obj_info, format, element, property or end_header, found " + quote_token(keyword));
    }
  }
  header.data_offset = lines.offset();
  header.data_line = lines.number() + 1;
  return header;
}

/// What the vertex and face elements mean: where x, y, z and the corner list are, and what is skipped.
struct PlyLayout {
  int vertex_element = -1;
  int face_element = -1;
  int xyz[3] = {-1, -1, -1};
  int corner_list = -1;
  long long n_vertices = 0;
  long long n_faces = 0;
};

PlyLayout plan_ply(const std::string& path, const PlyHeader& header) {
  PlyLayout layout;
  for (std::size_t e = 0; e < header.elements.size(); ++e) {
    const PlyElement& element = header.elements[e];
    if (element.name == "vertex") {
      layout.vertex_element = static_cast<int>(e);
      layout.n_vertices = element.count;
      static const char* const axes[] = {"x", "y", "z"};
      for (int c = 0; c < 3; ++c) {
        for (std::size_t p = 0; p < element.properties.size(); ++p) {
          if (element.properties[p].name == axes[c]) layout.xyz[c] = static_cast<int>(p);
        }
        if (layout.xyz[c] < 0) fail_in(path, std::string("element vertex has no property ") + axes[c]);
        if (element.properties[static_cast<std::size_t>(layout.xyz[c])].is_list) {
          fail_in(path, std::string("property ") + axes[c] + " of element vertex is a list, expected a number");
        }
      }
    } else if (element.name == "face") {
      layout.face_element = static_cast<int>(e);
      layout.n_faces = element.count;
      for (std::size_t p = 0; p < element.properties.size() && layout.corner_list < 0; ++p) {
        const PlyProperty& property = element.properties[p];
        if (property.name == "vertex_indices" || property.name == "vertex_index") {
          if (!property.is_list) fail_in(path, "property " + property.name + " of element face is not a list");
          if (!is_integer(property.type)) {
            fail_in(path, "property " + property.name + " of element face has type " + name_of(property.type) +
                              ", expected an integer type");
          }
          layout.corner_list = static_cast<int>(p);
        }
      }
      if (layout.corner_list < 0) fail_in(path, "element face has no list property vertex_indices");
    }
  }
  if (layout.vertex_element < 0) fail_in(path, "no vertices: the header has no element vertex");
  if (layout.n_vertices == 0) fail_in(path, "no vertices: element vertex has count 0");
  if (layout.n_vertices > max_count) fail_in(path, "too many vertices");
  if (layout.face_element < 0) fail_no_faces(path, "the header has no element face");
  if (layout.n_faces == 0) fail_no_faces(path, "element face has count 0");
  if (layout.n_faces > max_count) fail_in(path, "too many faces");
  return layout;
}

/// Collects vertices and fan-triangulated faces, checking values as they come.
struct PlyMesh {
  std::vector<double> coords;
  std::vector<int> triangles;
  std::vector<int> corners;
};

std::string instance_name(const PlyElement& element, long long i) { return element.name + " " + std::to_string(i); }

void read_ply_ascii(const std::string& path, const std::string& text, const PlyHeader& header, const PlyLayout& layout,
                    PlyMesh& mesh) {
  LineCursor lines(std::string_view(text).substr(header.data_offset), header.data_line);
  std::vector<std::string_view> tokens;
  std::string_view line;
  const auto next_content = [&]() {
    while (lines.next(line)) {
      split(line, tokens);
      if (!tokens.empty()) return true;
    }
    return false;
  };
  const auto value_of = [&](std::string_view token, PlyType type, const std::string& what) {
    if (!is_integer(type)) return number_at(path, lines.number(), token, what);
    long long lowest = 0;
    long long highest = 0;
    integer_range(type, lowest, highest);
    return static_cast<double>(
        integer_at(path, lines.number(), token, what + " (" + name_of(type) + ")", lowest, highest));
  };

  for (std::size_t e = 0; e < header.elements.size(); ++e) {
    const PlyElement& element = header.elements[e];
    if (element.properties.empty()) continue;
    const bool is_vertex = static_cast<int>(e) == layout.vertex_element;
    const bool is_face = static_cast<int>(e) == layout.face_element;
    for (long long i = 0; i < element.count; ++i) {
      if (!next_content()) {
        fail_at(path, lines.number(),
                "the file ends after " + std::to_string(i) + " of " + std::to_string(element.count) + " " +
                    element.name + " lines");
      }
      if (!is_vertex && !is_face) continue;
      const std::string what = instance_name(element, i);
      std::size_t t = 0;
      const auto take = [&](const PlyProperty& property) {
        if (t == tokens.size()) {
          fail_at(path, lines.number(), what + ": the line ends before property " + property.name);
        }
        return tokens[t++];
      };
      double xyz[3] = {0.0, 0.0, 0.0};
      for (std::size_t p = 0; p < element.properties.size(); ++p) {
        const PlyProperty& property = element.properties[p];
        const std::string label = what + " property " + property.name;
        if (!property.is_list) {
          const double value = value_of(take(property), property.type, label);
          for (int c = 0; c < 3; ++c) {
            if (is_vertex && layout.xyz[c] == static_cast<int>(p)) xyz[c] = value;
          }
          continue;
        }
        const auto n = static_cast<long long>(value_of(take(property), property.count_type, "the count of " + label));
        const bool corners = is_face && layout.corner_list == static_cast<int>(p);
        if (corners && n < 3) {
          fail_at(path, lines.number(), what + " has " + std::to_string(n) + " corners, expected at least 3");
        }
        if (n < 0) fail_at(path, lines.number(), "negative count " + std::to_string(n) + " of " + label);
        if (corners) mesh.corners.clear();
        for (long long k = 0; k < n; ++k) {
          const double value = value_of(take(property), property.type, label);
          if (!corners) continue;
          if (value < 0 || value >= static_cast<double>(layout.n_vertices)) {
            fail_at(path, lines.number(),
                    what + ": vertex index " + std::to_string(static_cast<long long>(value)) + " is out of range 0.." +
                        std::to_string(layout.n_vertices - 1));
          }
          mesh.corners.push_back(static_cast<int>(value));
        }
        if (corners) append_fan(mesh.triangles, mesh.corners.data(), mesh.corners.size());
      }
      if (t != tokens.size()) {
        fail_at(path, lines.number(),
                what + ": expected " + std::to_string(t) + " values, found " + std::to_string(tokens.size()));
      }
      if (is_vertex) mesh.coords.insert(mesh.coords.end(), xyz, xyz + 3);
    }
  }
  if (next_content()) fail_at(path, lines.number(), "unexpected " + quote_token(tokens[0]) + " after the last element");
}

/// Little-endian binary values with bounds checks that name the element being read.
class ByteCursor {
 public:
  ByteCursor(const std::string& path, std::string_view data, std::size_t offset)
      : path_(path), data_(data), pos_(offset) {}

  std::size_t position() const { return pos_; }
  std::size_t left() const { return data_.size() - pos_; }

  [[noreturn]] void fail_truncated(std::size_t needed, const std::string& what) const {
    fail_at_byte(path_, pos_,
                 "the file ends in " + what + " (needs " + std::to_string(needed) + " more bytes, " +
                     std::to_string(left()) + " left)");
  }

  void skip(std::size_t n, const std::string& what) {
    if (n > left()) fail_truncated(n, what);
    pos_ += n;
  }

  double value(PlyType type, const std::string& what) {
    const std::size_t n = size_of(type);
    if (n > left()) fail_truncated(n, what);
    std::uint64_t bits = 0;
    for (std::size_t k = 0; k < n; ++k) {
      bits |= static_cast<std::uint64_t>(static_cast<unsigned char>(data_[pos_ + k])) << (8 * k);
    }
    pos_ += n;
    switch (type) {
      case PlyType::int8: return static_cast<std::int8_t>(static_cast<std::uint8_t>(bits));
      case PlyType::uint8: return static_cast<double>(bits);
      case PlyType::int16: return static_cast<std::int16_t>(static_cast<std::uint16_t>(bits));
      case PlyType::uint16: return static_cast<double>(bits);
      case PlyType::int32: return static_cast<std::int32_t>(static_cast<std::uint32_t>(bits));
      case PlyType::uint32: return static_cast<double>(bits);
      case PlyType::float32: {
        const auto narrow = static_cast<std::uint32_t>(bits);
        float f = 0.0f;
        std::memcpy(&f, &narrow, sizeof f);
        return static_cast<double>(f);
      }
      case PlyType::float64: {
        double d = 0.0;
        std::memcpy(&d, &bits, sizeof d);
        return d;
      }
    }
    return 0.0;
  }

 private:
  const std::string& path_;
  std::string_view data_;
  std::size_t pos_;
};

void read_ply_binary(const std::string& path, const std::string& data, const PlyHeader& header, const PlyLayout& layout,
                     PlyMesh& mesh) {
  ByteCursor bytes(path, data, header.data_offset);
  for (std::size_t e = 0; e < header.elements.size(); ++e) {
    const PlyElement& element = header.elements[e];
    const bool is_vertex = static_cast<int>(e) == layout.vertex_element;
    const bool is_face = static_cast<int>(e) == layout.face_element;
    const auto position = [&](long long i) {
      return instance_name(element, i) + " of " + std::to_string(element.count);
    };

    bool fixed_size = true;
    std::size_t row_size = 0;
    for (const PlyProperty& property : element.properties) {
      fixed_size = fixed_size && !property.is_list;
      row_size += size_of(property.type);
    }
    if (!is_vertex && !is_face && fixed_size) {
      if (row_size == 0) continue;
      const auto complete = static_cast<long long>(bytes.left() / row_size);
      if (complete < element.count) {
        bytes.skip(static_cast<std::size_t>(complete) * row_size, element.name);
        bytes.fail_truncated(row_size, position(complete));
      }
      bytes.skip(static_cast<std::size_t>(element.count) * row_size, element.name);
      continue;
    }

    for (long long i = 0; i < element.count; ++i) {
      double xyz[3] = {0.0, 0.0, 0.0};
      for (std::size_t p = 0; p < element.properties.size(); ++p) {
        const PlyProperty& property = element.properties[p];
        const std::string what = position(i) + ", property " + property.name;
        if (!property.is_list) {
          const std::size_t at = bytes.position();
          const double value = bytes.value(property.type, what);
          for (int c = 0; c < 3; ++c) {
            if (!is_vertex || layout.xyz[c] != static_cast<int>(p)) continue;
            if (!std::isfinite(value)) {
              fail_at_byte(path, at,
                           instance_name(element, i) + ": property " + property.name + " is " +
                               (std::isnan(value) ? "nan" : "inf") + ", expected a finite number");
            }
            xyz[c] = value;
          }
          continue;
        }
        const std::size_t count_at = bytes.position();
        const double count = bytes.value(property.count_type, "the count of " + what);
        const bool corners = is_face && layout.corner_list == static_cast<int>(p);
        if (corners && count < 3) {
          fail_at_byte(path, count_at,
                       instance_name(element, i) + " has " + std::to_string(static_cast<long long>(count)) +
                           " corners, expected at least 3");
        }
        if (count < 0) {
          fail_at_byte(path, count_at,
                       "negative count " + std::to_string(static_cast<long long>(count)) + " of " + what);
        }
        const auto n = static_cast<std::size_t>(count);
        if (!corners) {
          const std::size_t item = size_of(property.type);
          if (n > bytes.left() / item) bytes.fail_truncated(n * item, what);
          bytes.skip(n * item, what);
          continue;
        }
        mesh.corners.clear();
        for (std::size_t k = 0; k < n; ++k) {
          const std::size_t at = bytes.position();
          const double index = bytes.value(property.type, what);
          if (index < 0 || index >= static_cast<double>(layout.n_vertices)) {
            fail_at_byte(path, at,
                         instance_name(element, i) + ": vertex index " + std::to_string(static_cast<long long>(index)) +
                             " is out of range 0.." + std::to_string(layout.n_vertices - 1));
          }
          mesh.corners.push_back(static_cast<int>(index));
        }
        append_fan(mesh.triangles, mesh.corners.data(), mesh.corners.size());
      }
      if (is_vertex) mesh.coords.insert(mesh.coords.end(), xyz, xyz + 3);
    }
  }
  if (bytes.left() != 0) {
    fail_at_byte(path, bytes.position(), std::to_string(bytes.left()) + " bytes after the last element");
  }
}

}  // namespace

Shape read_ply(const std::string& path) {
  const std::string data = read_file(path);
  const PlyHeader header = parse_ply_header(path, data);
  const PlyLayout layout = plan_ply(path, header);
  PlyMesh mesh;
  mesh.coords.reserve(std::min<std::size_t>(static_cast<std::size_t>(layout.n_vertices) * 3, data.size() / 2));
  if (header.binary) {
    read_ply_binary(path, data, header, layout, mesh);
  } else {
    read_ply_ascii(path, data, header, layout, mesh);
  }
  return make_shape(path, mesh.coords, 3, mesh.triangles);
}

// ---------------------------------------------------------------------------------------------------- text

Shape read_polygon(const std::string& path) {
  const std::string text = read_file(path);
  LineCursor lines(text);
  std::vector<std::string_view> tokens;
  std::vector<double> coords;
  while (next_tokens(lines, tokens)) {
    const std::string what = "vertex " + std::to_string(coords.size() / 2);
    if (tokens.size() != 2) {
      fail_at(path, lines.number(),
              "expected 2 numbers (x y) for " + what + ", found " + std::to_string(tokens.size()));
    }
    for (const std::string_view token : tokens) coords.push_back(number_at(path, lines.number(), token, what));
    if (coords.size() / 2 > static_cast<std::size_t>(max_count)) fail_in(path, "too many vertices");
  }
  if (coords.empty()) fail_no_vertices(path, text, "expected lines of 'x y'");
  if (coords.size() < 6) {
    fail_in(path, "a polygon needs at least 3 vertices, found " + std::to_string(coords.size() / 2));
  }
  return make_shape(path, coords, 2, {});
}

Shape read_shape(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw Error(Exit::no_input, path + ": is a folder, expected a shape file (.obj, .off, .ply, .txt or .xy)");
  const std::string ext = detail::lower_extension(path);
  if (ext == "obj") return read_obj(path);
  if (ext == "off") return read_off(path);
  if (ext == "ply") return read_ply(path);
  if (ext == "txt" || ext == "xy") return read_polygon(path);
  const std::string found = ext.empty() ? std::string("no extension") : "the extension ." + ext;
  throw Error(Exit::usage, path + ": unknown shape file type (" + found + "): expected .obj, .off, .ply, .txt or .xy");
}

void check_correspondence(const std::vector<Shape>& shapes) {
  if (shapes.empty()) return;
  const Shape& first = shapes[0];
  for (std::size_t s = 1; s < shapes.size(); ++s) {
    const Shape& shape = shapes[s];
    const auto fail = [&](const std::string& what) { throw Error(Exit::data, shape.source + ": " + what); };
    if (shape.dim() != first.dim()) {
      fail("has dimension " + std::to_string(shape.dim()) + ", " + first.source + " has dimension " +
           std::to_string(first.dim()));
    }
    if (shape.n_vertices() != first.n_vertices()) {
      fail("has " + std::to_string(shape.n_vertices()) + " vertices, " + first.source + " has " +
           std::to_string(first.n_vertices()));
    }
    if (shape.n_faces() != first.n_faces() || shape.F.cols() != first.F.cols()) {
      fail("has " + std::to_string(shape.n_faces()) + " faces, " + first.source + " has " +
           std::to_string(first.n_faces()));
    }
    for (int f = 0; f < shape.n_faces(); ++f) {
      if (shape.F.row(f) == first.F.row(f)) continue;
      const auto text = [](const Shape& of, int face) {
        std::string out = "(";
        for (Eigen::Index c = 0; c < of.F.cols(); ++c) out += (c ? " " : "") + std::to_string(of.F(face, c));
        return out + ")";
      };
      fail("face " + std::to_string(f) + " is " + text(shape, f) + ", " + first.source + "'s face " +
           std::to_string(f) + " is " + text(first, f) + " (faces and vertices counted from 0)");
    }
  }
}

Eigen::VectorXd read_mask(const std::string& path, int n_vertices) {
  const std::string text = read_file(path);
  LineCursor lines(text);
  std::vector<std::string_view> tokens;
  std::vector<double> values;
  const std::string expected = "expected " + std::to_string(n_vertices) + " (one per vertex)";
  while (next_tokens(lines, tokens)) {
    if (tokens.size() != 1) {
      fail_at(path, lines.number(), "expected one mask value per line, found " + std::to_string(tokens.size()));
    }
    if (values.size() == static_cast<std::size_t>(std::max(n_vertices, 0))) {
      fail_at(path, lines.number(), "too many mask values: " + expected);
    }
    const double value = number_at(path, lines.number(), tokens[0], "mask value " + std::to_string(values.size()));
    if (value < 0.0 || value > 1.0) {
      fail_at(path, lines.number(), "mask value " + quote_token(tokens[0]) + " is outside [0, 1]");
    }
    values.push_back(value);
  }
  if (values.size() != static_cast<std::size_t>(std::max(n_vertices, 0))) {
    fail_in(path, "found " + std::to_string(values.size()) + " mask values, " + expected);
  }
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

std::vector<int> read_indices(const std::string& path, int n_vertices) {
  const std::string text = read_file(path);
  LineCursor lines(text);
  std::vector<std::string_view> tokens;
  std::vector<int> indices;
  while (next_tokens(lines, tokens)) {
    if (tokens.size() != 1) {
      fail_at(path, lines.number(), "expected one vertex index per line, found " + std::to_string(tokens.size()));
    }
    const double value = number_at(path, lines.number(), tokens[0], "vertex index");
    if (value != std::floor(value) || value < 0 || value >= n_vertices) {
      fail_at(path, lines.number(),
              "vertex index " + quote_token(tokens[0]) + " is not a whole number in [0, " + std::to_string(n_vertices) + ")");
    }
    indices.push_back(static_cast<int>(value));
  }
  if (indices.empty()) fail_in(path, "no vertex indices: expected one 0-based index per line");
  return indices;
}

Eigen::MatrixXd read_weights(const std::string& path, int n_shapes) {
  const std::string text = read_file(path);
  LineCursor lines(text);
  std::vector<std::string_view> tokens;
  std::vector<double> values;
  std::size_t rows = 0;
  while (next_tokens(lines, tokens)) {
    if (tokens.size() != static_cast<std::size_t>(std::max(n_shapes, 0))) {
      fail_at(
          path, lines.number(),
          "expected " + std::to_string(n_shapes) + " weights (one per shape), found " + std::to_string(tokens.size()));
    }
    for (std::size_t c = 0; c < tokens.size(); ++c) {
      values.push_back(number_at(path, lines.number(), tokens[c],
                                 "the weight of shape " + std::to_string(c) + " in frame " + std::to_string(rows)));
    }
    ++rows;
  }
  if (rows == 0) {
    if (is_blank(text)) fail_in(path, "the file is empty: expected rows of " + std::to_string(n_shapes) + " weights");
    fail_in(path, "no weight rows: expected rows of " + std::to_string(n_shapes) + " weights (one per shape)");
  }
  Eigen::MatrixXd weights(static_cast<Eigen::Index>(rows), n_shapes);
  for (std::size_t r = 0; r < rows; ++r) {
    for (int c = 0; c < n_shapes; ++c) weights(static_cast<Eigen::Index>(r), c) = values[r * n_shapes + c];
  }
  return weights;
}

}  // namespace morphcl
