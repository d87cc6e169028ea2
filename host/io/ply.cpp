// PLY: the shape reader (ASCII or binary little-endian, any elements and properties, which it skips unless they are
// the vertices' x y z or the faces' corner lists) and the frame writer (binary little-endian).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "io/format_writer.hpp"
#include "io/parse.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl {

using detail::append_fan;
using detail::fail_at;
using detail::fail_at_byte;
using detail::fail_in;
using detail::fail_no_faces;
using detail::integer_at;
using detail::is_blank;
using detail::LineCursor;
using detail::make_shape;
using detail::max_count;
using detail::number_at;
using detail::parse_double;
using detail::parse_integer;
using detail::Parsed;
using detail::quote_token;
using detail::read_file;
using detail::split;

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
  // A value, its label (what()) made only for an error: a string per value cost more than its parse.
  const auto value_of = [&](std::string_view token, PlyType type, const auto& what) {
    if (!is_integer(type)) {
      double value = 0.0;
      if (parse_double(token, value) == Parsed::ok) return value;
      return number_at(path, lines.number(), token, what());
    }
    long long lowest = 0;
    long long highest = 0;
    integer_range(type, lowest, highest);
    long long value = 0;
    if (parse_integer(token, value) && value >= lowest && value <= highest) return static_cast<double>(value);
    return static_cast<double>(
        integer_at(path, lines.number(), token, what() + " (" + name_of(type) + ")", lowest, highest));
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
      const auto what = [&] { return instance_name(element, i); };
      std::size_t t = 0;
      const auto take = [&](const PlyProperty& property) {
        if (t == tokens.size()) {
          fail_at(path, lines.number(), what() + ": the line ends before property " + property.name);
        }
        return tokens[t++];
      };
      double xyz[3] = {0.0, 0.0, 0.0};
      for (std::size_t p = 0; p < element.properties.size(); ++p) {
        const PlyProperty& property = element.properties[p];
        const auto label = [&] { return what() + " property " + property.name; };
        if (!property.is_list) {
          const double value = value_of(take(property), property.type, label);
          for (int c = 0; c < 3; ++c) {
            if (is_vertex && layout.xyz[c] == static_cast<int>(p)) xyz[c] = value;
          }
          continue;
        }
        const auto n = static_cast<long long>(
            value_of(take(property), property.count_type, [&] { return "the count of " + label(); }));
        const bool corners = is_face && layout.corner_list == static_cast<int>(p);
        if (corners && n < 3) {
          fail_at(path, lines.number(), what() + " has " + std::to_string(n) + " corners, expected at least 3");
        }
        if (n < 0) fail_at(path, lines.number(), "negative count " + std::to_string(n) + " of " + label());
        if (corners) mesh.corners.clear();
        for (long long k = 0; k < n; ++k) {
          const double value = value_of(take(property), property.type, label);
          if (!corners) continue;
          if (value < 0 || value >= static_cast<double>(layout.n_vertices)) {
            fail_at(path, lines.number(),
                    what() + ": vertex index " + std::to_string(static_cast<long long>(value)) +
                        " is out of range 0.." + std::to_string(layout.n_vertices - 1));
          }
          mesh.corners.push_back(static_cast<int>(value));
        }
        if (corners) append_fan(mesh.triangles, mesh.corners.data(), mesh.corners.size());
      }
      if (t != tokens.size()) {
        fail_at(path, lines.number(),
                what() + ": expected " + std::to_string(t) + " values, found " + std::to_string(tokens.size()));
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

  // what(): the label of what is read, made only for an error.
  template <class Label>
  void skip(std::size_t n, const Label& what) {
    if (n > left()) fail_truncated(n, what());
    pos_ += n;
  }

  template <class Label>
  double value(PlyType type, const Label& what) {
    const std::size_t n = size_of(type);
    if (n > left()) fail_truncated(n, what());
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
        bytes.skip(static_cast<std::size_t>(complete) * row_size, [&] { return element.name; });
        bytes.fail_truncated(row_size, position(complete));
      }
      bytes.skip(static_cast<std::size_t>(element.count) * row_size, [&] { return element.name; });
      continue;
    }

    for (long long i = 0; i < element.count; ++i) {
      double xyz[3] = {0.0, 0.0, 0.0};
      for (std::size_t p = 0; p < element.properties.size(); ++p) {
        const PlyProperty& property = element.properties[p];
        const auto what = [&] { return position(i) + ", property " + property.name; };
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
        const double count = bytes.value(property.count_type, [&] { return "the count of " + what(); });
        const bool corners = is_face && layout.corner_list == static_cast<int>(p);
        if (corners && count < 3) {
          fail_at_byte(path, count_at,
                       instance_name(element, i) + " has " + std::to_string(static_cast<long long>(count)) +
                           " corners, expected at least 3");
        }
        if (count < 0) {
          fail_at_byte(path, count_at,
                       "negative count " + std::to_string(static_cast<long long>(count)) + " of " + what());
        }
        const auto n = static_cast<std::size_t>(count);
        if (!corners) {
          const std::size_t item = size_of(property.type);
          if (n > bytes.left() / item) bytes.fail_truncated(n * item, what());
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

namespace detail {
namespace {

class PlyWriter : public FormatWriter {
 public:
  using FormatWriter::FormatWriter;

  void write_frame(FrameFile& file, const FrameBlock& block, int f) override {
    const FrameOutput& o = output_;
    const Precision precision = block.precision();
    const int n_vertices = o.n_vertices;
    const int n_faces = static_cast<int>(o.faces.rows());
    std::string& buffer = file.buffer;
    const char* type = precision == Precision::f32 ? "float" : "double";
    std::string properties;
    for (const char* name : {"x", "y", "z"}) properties += std::string("property ") + type + " " + name + "\n";
    if (o.spec.normals)
      for (const char* name : {"nx", "ny", "nz"}) properties += std::string("property ") + type + " " + name + "\n";
    buffer += std::string("ply\nformat binary_little_endian 1.0\ncomment written by morphcl\nelement vertex ") +
              std::to_string(n_vertices) + "\n" + properties + "element face " + std::to_string(n_faces) +
              "\nproperty list uchar int vertex_indices\nend_header\n";
    const std::size_t offset = static_cast<std::size_t>(f) * block.values_per_frame();
    if (o.spec.normals) {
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
        file.flush(false);
      }
    } else if (host_is_little_endian()) {
      // The block's values are the file's bytes already: written straight from it.
      file.flush(true);
      if (precision == Precision::f32) {
        file.write(block.f32 + offset, block.values_per_frame() * sizeof(float));
      } else {
        file.write(block.f64 + offset, block.values_per_frame() * sizeof(double));
      }
    } else if (precision == Precision::f32) {
      append_little_endian(buffer, block.f32 + offset, block.values_per_frame());
    } else {
      append_little_endian(buffer, block.f64 + offset, block.values_per_frame());
    }
    // Every frame has the same faces: their bytes are made once.
    if (ply_faces_.empty() && n_faces > 0) {
      ply_faces_.reserve(static_cast<std::size_t>(n_faces) * 13);
      for (int t = 0; t < n_faces; ++t) {
        ply_faces_ += '\x03';
        const std::int32_t corners[3] = {o.faces(t, 0), o.faces(t, 1), o.faces(t, 2)};
        append_little_endian(ply_faces_, corners, 3);
      }
    }
    file.flush(true);
    file.write(ply_faces_);
  }

 private:
  std::string ply_faces_;  ///< the face element of every frame, made by the first one
};

}  // namespace

std::unique_ptr<FormatWriter> make_ply_writer(const FrameOutput& output) { return std::make_unique<PlyWriter>(output); }

}  // namespace detail
}  // namespace morphcl
