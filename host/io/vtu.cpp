// VTK XML UnstructuredGrid (.vtu): the reader (one Piece; ASCII or inline base64 binary DataArrays; its tetrahedra,
// or its triangles when it has none) and the frame writer (ASCII, one file per frame).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "io/format_writer.hpp"
#include "io/parse.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl {
namespace {

using detail::fail_at;
using detail::fail_in;
using detail::max_count;
using detail::quote_token;

constexpr long long kVtkTriangle = 5;
constexpr long long kVtkTetra = 10;

struct XmlTag {
  std::string_view name;
  std::vector<std::pair<std::string_view, std::string_view>> attributes;
  bool closing = false;       ///< </name>
  bool self_closing = false;  ///< <name ... />
  std::size_t begin = 0;      ///< the offset of '<'
  std::size_t end = 0;        ///< the offset after '>'

  /// The attribute's value, or `absent` when the tag has none of that name.
  std::string_view attribute(std::string_view key, std::string_view absent = {}) const {
    for (const auto& a : attributes)
      if (a.first == key) return a.second;
    return absent;
  }
  bool has(std::string_view key) const {
    for (const auto& a : attributes)
      if (a.first == key) return true;
    return false;
  }
};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
bool is_name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
         c == '.' || c == ':';
}

/// A DataArray's element type: its size in bytes and whether it is a float.
struct ElementType {
  std::size_t size = 0;
  bool is_float = false;
  bool is_signed = false;
};

bool element_type(std::string_view name, ElementType& type) {
  struct Entry {
    const char* name;
    ElementType type;
  };
  static const Entry kTypes[] = {
      {"Int8", {1, false, true}},    {"UInt8", {1, false, false}},  {"Int16", {2, false, true}},
      {"UInt16", {2, false, false}}, {"Int32", {4, false, true}},   {"UInt32", {4, false, false}},
      {"Int64", {8, false, true}},   {"UInt64", {8, false, false}}, {"Float32", {4, true, true}},
      {"Float64", {8, true, true}},
  };
  for (const Entry& e : kTypes) {
    if (name == e.name) {
      type = e.type;
      return true;
    }
  }
  return false;
}

class VtuReader {
 public:
  VtuReader(const std::string& path, const std::string& text) : path_(path), text_(text) {}

  Shape read() {
    if (detail::is_blank(text_)) fail_in(path_, "the file is empty");
    std::vector<std::string_view> open;
    XmlTag tag;
    bool root_seen = false;
    while (next_tag(tag)) {
      if (tag.closing) {
        if (open.empty() || open.back() != tag.name) {
          fail(tag.begin, "unexpected </" + std::string(tag.name) + ">" +
                              (open.empty() ? std::string() : ", expected </" + std::string(open.back()) + ">"));
        }
        open.pop_back();
        continue;
      }
      if (!root_seen) {
        root(tag);
        root_seen = true;
      } else if (open.empty()) {
        fail(tag.begin, "<" + std::string(tag.name) + "> after the end of <VTKFile>");
      } else if (tag.name == "Piece" && open.back() == "UnstructuredGrid") {
        piece(tag);
      } else if (tag.name == "DataArray" && open.size() >= 2 && open[open.size() - 2] == "Piece" &&
                 (open.back() == "Points" || open.back() == "Cells")) {
        data_array(tag, open.back() == "Points");
      }
      if (!tag.self_closing) open.push_back(tag.name);
    }
    if (!root_seen) fail_in(path_, "no <VTKFile> element: expected a VTK XML UnstructuredGrid file");
    if (!open.empty()) fail(text_.size(), "the file ends inside <" + std::string(open.back()) + ">");
    if (pieces_ == 0) fail_in(path_, "no <Piece> in <UnstructuredGrid>");
    return shape();
  }

 private:
  [[noreturn]] void fail(std::size_t offset, const std::string& what) const { fail_at(path_, line_of(offset), what); }

  long line_of(std::size_t offset) const {
    const std::size_t end = std::min(offset, text_.size());
    return 1 + static_cast<long>(std::count(text_.begin(), text_.begin() + static_cast<std::ptrdiff_t>(end), '\n'));
  }

  /// The next start or end tag from pos_ on; declarations, comments and DOCTYPE are skipped.
  bool next_tag(XmlTag& tag) {
    for (;;) {
      const std::size_t lt = text_.find('<', pos_);
      if (lt == std::string::npos) return false;
      const auto skip_to = [&](const char* close, const char* what) {
        const std::size_t found = text_.find(close, lt);
        if (found == std::string::npos) fail(lt, std::string("the file ends inside ") + what);
        pos_ = found + std::strlen(close);
      };
      if (text_.compare(lt, 4, "<!--") == 0) {
        skip_to("-->", "a comment");
      } else if (text_.compare(lt, 2, "<?") == 0) {
        skip_to("?>", "a declaration");
      } else if (text_.compare(lt, 2, "<!") == 0) {
        skip_to(">", "a declaration");
      } else {
        parse_tag(lt, tag);
        return true;
      }
    }
  }

  void parse_tag(std::size_t lt, XmlTag& tag) {
    tag = XmlTag();
    tag.begin = lt;
    std::size_t i = lt + 1;
    if (i < text_.size() && text_[i] == '/') {
      tag.closing = true;
      ++i;
    }
    const std::size_t name_start = i;
    while (i < text_.size() && is_name_char(text_[i])) ++i;
    if (i == name_start) fail(lt, "expected an element name after '<'");
    tag.name = std::string_view(text_).substr(name_start, i - name_start);
    for (;;) {
      while (i < text_.size() && is_space(text_[i])) ++i;
      if (i >= text_.size()) fail(lt, "the file ends inside the tag <" + std::string(tag.name) + ">");
      if (text_[i] == '>') {
        ++i;
        break;
      }
      if (text_[i] == '/' && !tag.closing && i + 1 < text_.size() && text_[i + 1] == '>') {
        tag.self_closing = true;
        i += 2;
        break;
      }
      if (tag.closing) fail(i, "expected '>' to end </" + std::string(tag.name) + ">");
      const std::size_t key_start = i;
      while (i < text_.size() && is_name_char(text_[i])) ++i;
      if (i == key_start) {
        fail(i, "expected an attribute or '>' in <" + std::string(tag.name) + ">, found " +
                    quote_token(std::string_view(text_).substr(i, 1)));
      }
      const std::string_view key = std::string_view(text_).substr(key_start, i - key_start);
      while (i < text_.size() && is_space(text_[i])) ++i;
      if (i >= text_.size() || text_[i] != '=') fail(i, "expected '=' after the attribute " + std::string(key));
      ++i;
      while (i < text_.size() && is_space(text_[i])) ++i;
      if (i >= text_.size() || (text_[i] != '"' && text_[i] != '\'')) {
        fail(i, "expected a quoted value for the attribute " + std::string(key));
      }
      const char quote = text_[i];
      const std::size_t close = text_.find(quote, i + 1);
      if (close == std::string::npos) fail(i, "the value of the attribute " + std::string(key) + " is not closed");
      tag.attributes.emplace_back(key, std::string_view(text_).substr(i + 1, close - i - 1));
      i = close + 1;
    }
    tag.end = i;
    pos_ = i;
  }

  long long count_attribute(const XmlTag& tag, std::string_view key) const {
    if (!tag.has(key)) fail(tag.begin, "<" + std::string(tag.name) + "> has no " + std::string(key));
    const std::string_view value = tag.attribute(key);
    long long n = 0;
    if (!detail::parse_integer(value, n) || n < 0 || n > max_count) {
      fail(tag.begin, std::string(key) + " " + quote_token(value) + " is not a count in 0.." +
                          std::to_string(max_count));
    }
    return n;
  }

  void root(const XmlTag& tag) {
    if (tag.name != "VTKFile") fail(tag.begin, "expected <VTKFile>, found <" + std::string(tag.name) + ">");
    const std::string_view type = tag.attribute("type");
    if (type != "UnstructuredGrid") {
      fail(tag.begin, "a VTK file of type " + quote_token(type) + ": expected UnstructuredGrid (a .vtu file)");
    }
    const std::string_view order = tag.attribute("byte_order", "LittleEndian");
    if (order != "LittleEndian" && order != "BigEndian") {
      fail(tag.begin, "byte_order " + quote_token(order) + ": expected LittleEndian or BigEndian");
    }
    big_endian_ = order == "BigEndian";
    const std::string_view header = tag.attribute("header_type", "UInt32");
    if (header != "UInt32" && header != "UInt64") {
      fail(tag.begin, "header_type " + quote_token(header) + ": expected UInt32 or UInt64");
    }
    header_bytes_ = header == "UInt64" ? 8 : 4;
    if (!tag.attribute("compressor").empty()) {
      fail(tag.begin, "a compressed file (" + std::string(tag.attribute("compressor")) +
                          "): morphcl reads uncompressed .vtu files (ASCII or binary DataArrays)");
    }
  }

  void piece(const XmlTag& tag) {
    if (++pieces_ > 1) fail(tag.begin, "a second <Piece>: morphcl reads .vtu files of one piece");
    n_points_ = count_attribute(tag, "NumberOfPoints");
    n_cells_ = count_attribute(tag, "NumberOfCells");
    piece_offset_ = tag.begin;
  }

  /// The text of a DataArray: from the end of its start tag to the next '<'.
  std::string_view content(const XmlTag& tag) const {
    if (tag.self_closing) return {};
    const std::size_t lt = text_.find('<', tag.end);
    return std::string_view(text_).substr(tag.end, (lt == std::string::npos ? text_.size() : lt) - tag.end);
  }

  void data_array(const XmlTag& tag, bool in_points) {
    std::string_view name = tag.attribute("Name");
    if (in_points) {
      if (points_seen_) return;  // a second array of <Points> is not ours to read
      points_seen_ = true;
      const std::string_view components = tag.attribute("NumberOfComponents", "1");
      if (components != "3") {
        fail(tag.begin, "the points have NumberOfComponents " + quote_token(components) + ", expected 3");
      }
      points_line_ = line_of(tag.begin);
      points_ = values<double>(tag, "the points");
      return;
    }
    if (name == "connectivity") {
      connectivity_ = values<long long>(tag, "connectivity");
      connectivity_line_ = line_of(tag.begin);
    } else if (name == "offsets") {
      offsets_ = values<long long>(tag, "offsets");
      offsets_line_ = line_of(tag.begin);
    } else if (name == "types") {
      types_ = values<long long>(tag, "types");
      types_line_ = line_of(tag.begin);
    }
  }

  /// The values of a DataArray, ASCII or inline binary (base64 of a byte count and the bytes).
  template <typename T>
  std::vector<T> values(const XmlTag& tag, const std::string& what) const {
    ElementType type;
    const std::string_view type_name = tag.attribute("type");
    if (!element_type(type_name, type)) {
      fail(tag.begin, "the DataArray of " + what + " has type " + quote_token(type_name) +
                          ", expected Int8..Int64, UInt8..UInt64, Float32 or Float64");
    }
    constexpr bool want_float = std::is_floating_point_v<T>;
    if (type.is_float && !want_float) {
      fail(tag.begin, "the DataArray of " + what + " has type " + std::string(type_name) + ", expected an integer type");
    }
    const std::string_view format = tag.attribute("format", "ascii");
    const std::string_view text = content(tag);
    std::vector<T> out;
    if (format == "ascii") {
      std::size_t i = 0;
      while (i < text.size()) {
        while (i < text.size() && is_space(text[i])) ++i;
        const std::size_t start = i;
        while (i < text.size() && !is_space(text[i])) ++i;
        if (i == start) break;
        const std::string_view token = text.substr(start, i - start);
        const std::size_t offset = tag.end + start;
        if constexpr (want_float) {
          double value = 0.0;
          const detail::Parsed parsed = detail::parse_double(token, value);
          if (parsed != detail::Parsed::ok) {
            fail(offset, detail::number_problem(parsed, token, "value " + std::to_string(out.size()) + " of " + what));
          }
          out.push_back(value);
        } else {
          long long value = 0;
          if (!detail::parse_integer(token, value)) {
            fail(offset, "expected an integer for value " + std::to_string(out.size()) + " of " + what + ", found " +
                             quote_token(token));
          }
          out.push_back(value);
        }
      }
      return out;
    }
    if (format != "binary") {
      fail(tag.begin, "the DataArray of " + what + " has format " + quote_token(format) +
                          ": morphcl reads ascii and binary (inline base64), not appended data");
    }
    const std::string bytes = base64(tag, text, what);
    if (bytes.size() < header_bytes_) {
      fail(tag.begin, "the binary DataArray of " + what + " is shorter than its byte count header");
    }
    std::uint64_t declared = 0;
    for (std::size_t k = 0; k < header_bytes_; ++k) {
      const auto byte = static_cast<unsigned char>(bytes[big_endian_ ? k : header_bytes_ - 1 - k]);
      declared = declared << 8 | byte;
    }
    if (declared != bytes.size() - header_bytes_) {
      fail(tag.begin, "the binary DataArray of " + what + " says it holds " + std::to_string(declared) +
                          " bytes, its data holds " + std::to_string(bytes.size() - header_bytes_));
    }
    if (declared % type.size != 0) {
      fail(tag.begin, "the binary DataArray of " + what + " holds " + std::to_string(declared) +
                          " bytes, not a whole number of " + std::string(type_name) + " values");
    }
    const std::size_t n = static_cast<std::size_t>(declared) / type.size;
    out.reserve(n);
    for (std::size_t k = 0; k < n; ++k) {
      unsigned char raw[8];
      for (std::size_t b = 0; b < type.size; ++b) {
        const std::size_t from = header_bytes_ + k * type.size + (big_endian_ ? type.size - 1 - b : b);
        raw[b] = static_cast<unsigned char>(bytes[from]);  // raw is little-endian
      }
      std::uint64_t bits = 0;
      for (std::size_t b = type.size; b-- > 0;) bits = bits << 8 | raw[b];
      if (type.is_float) {
        double value = 0.0;
        if (type.size == 4) {
          const auto word = static_cast<std::uint32_t>(bits);
          float f = 0.0f;
          std::memcpy(&f, &word, 4);
          value = f;
        } else {
          std::memcpy(&value, &bits, 8);
        }
        if (!(value - value == 0.0)) {
          fail(tag.begin, "value " + std::to_string(k) + " of " + what + " is not a finite number");
        }
        out.push_back(static_cast<T>(value));
      } else {
        long long value = 0;
        if (type.is_signed && type.size < 8 && (bits >> (8 * type.size - 1)) != 0) {
          value = static_cast<long long>(bits) - (1LL << (8 * type.size - 1)) * 2;
        } else if (!type.is_signed && bits > static_cast<std::uint64_t>(max_count)) {
          value = -1;  // beyond any count or index: reported as out of range where it is used
        } else {
          value = static_cast<long long>(bits);
        }
        out.push_back(static_cast<T>(value));
      }
    }
    return out;
  }

  /// Base64 (RFC 4648) with whitespace ignored; '=' padding may end any group of four, as writers that encode the
  /// header and the data separately leave it.
  std::string base64(const XmlTag& tag, std::string_view text, const std::string& what) const {
    std::string out;
    out.reserve(text.size() / 4 * 3);
    unsigned group[4];
    int filled = 0, padding = 0;
    for (std::size_t i = 0; i < text.size(); ++i) {
      const char c = text[i];
      if (is_space(c)) continue;
      int value = -1;
      if (c >= 'A' && c <= 'Z') value = c - 'A';
      if (c >= 'a' && c <= 'z') value = c - 'a' + 26;
      if (c >= '0' && c <= '9') value = c - '0' + 52;
      if (c == '+') value = 62;
      if (c == '/') value = 63;
      if (c == '=') {
        if (filled < 2) fail(tag.end + i, "misplaced '=' in the base64 data of " + what);
        value = 0;
        ++padding;
      } else if (value < 0) {
        fail(tag.end + i, "expected base64 data for " + what + ", found " + quote_token(text.substr(i, 1)));
      } else if (padding > 0) {
        fail(tag.end + i, "base64 data after '=' padding inside a group of four in " + what);
      }
      group[filled++] = static_cast<unsigned>(value);
      if (filled == 4) {
        const unsigned word = group[0] << 18 | group[1] << 12 | group[2] << 6 | group[3];
        const char bytes[3] = {static_cast<char>(word >> 16), static_cast<char>(word >> 8 & 0xff),
                               static_cast<char>(word & 0xff)};
        out.append(bytes, static_cast<std::size_t>(3 - padding));
        filled = 0;
        padding = 0;
      }
    }
    if (filled != 0) fail(tag.end + text.size(), "the base64 data of " + what + " ends inside a group of four");
    return out;
  }

  Shape shape() const {
    const std::string piece = "the <Piece> (line " + std::to_string(line_of(piece_offset_)) + ")";
    if (!points_seen_) fail_in(path_, piece + " has no <Points> DataArray");
    if (points_.size() != static_cast<std::size_t>(n_points_) * 3) {
      fail_at(path_, points_line_,
              "the points hold " + std::to_string(points_.size()) + " values, NumberOfPoints " +
                  std::to_string(n_points_) + " needs " + std::to_string(n_points_ * 3));
    }
    if (n_points_ == 0) fail_in(path_, "no points: NumberOfPoints is 0");
    const auto cells = static_cast<std::size_t>(n_cells_);
    if (n_cells_ > 0 && (types_line_ == 0 || offsets_line_ == 0 || connectivity_line_ == 0)) {
      fail_in(path_, piece + " needs the <Cells> DataArrays connectivity, offsets and types");
    }
    if (types_.size() != cells) {
      fail_at(path_, types_line_, "the types hold " + std::to_string(types_.size()) +
                                      " values, NumberOfCells is " + std::to_string(n_cells_));
    }
    if (offsets_.size() != cells) {
      fail_at(path_, offsets_line_, "the offsets hold " + std::to_string(offsets_.size()) +
                                        " values, NumberOfCells is " + std::to_string(n_cells_));
    }
    long long previous = 0;
    for (std::size_t c = 0; c < cells; ++c) {
      if (offsets_[c] < previous || offsets_[c] > static_cast<long long>(connectivity_.size())) {
        fail_at(path_, offsets_line_,
                "offset " + std::to_string(c) + " is " + std::to_string(offsets_[c]) + ", expected " +
                    std::to_string(previous) + ".." + std::to_string(connectivity_.size()) +
                    " (the offsets increase up to the connectivity's length)");
      }
      previous = offsets_[c];
    }
    const bool any_tet = std::find(types_.begin(), types_.end(), kVtkTetra) != types_.end();
    const long long wanted = any_tet ? kVtkTetra : kVtkTriangle;
    const std::size_t corners_per_cell = any_tet ? 4 : 3;
    const char* cell_name = any_tet ? "tetrahedron " : "triangle ";
    std::vector<int> corners;
    long long begin = 0;
    for (std::size_t c = 0; c < cells; ++c) {
      const long long end = offsets_[c];
      if (types_[c] == wanted) {
        const std::string what = cell_name + std::to_string(corners.size() / corners_per_cell) + " (cell " +
                                 std::to_string(c) + ")";
        if (end - begin != static_cast<long long>(corners_per_cell)) {
          fail_at(path_, offsets_line_,
                  what + " has " + std::to_string(end - begin) + " points, expected " +
                      std::to_string(corners_per_cell));
        }
        int vertices[4] = {0, 0, 0, 0};
        for (std::size_t k = 0; k < corners_per_cell; ++k) {
          const long long index = connectivity_[static_cast<std::size_t>(begin) + k];
          if (index < 0 || index >= n_points_) {
            fail_at(path_, connectivity_line_,
                    "point " + std::to_string(index) + " of " + what + " is out of range 0.." +
                        std::to_string(n_points_ - 1));
          }
          vertices[k] = static_cast<int>(index);
        }
        const int repeated = any_tet ? detail::repeated_corner(vertices) : -1;
        if (repeated >= 0) {
          fail_at(path_, connectivity_line_, what + " names point " + std::to_string(repeated) + " twice");
        }
        corners.insert(corners.end(), vertices, vertices + corners_per_cell);
      }
      begin = end;
    }
    if (corners.empty()) {
      fail_in(path_, "no tetrahedra (VTK_TETRA, cell type 10) and no triangles (VTK_TRIANGLE, type 5) among its " +
                         std::to_string(n_cells_) + " cells");
    }
    if (any_tet) return detail::make_tet_shape(path_, points_, corners);
    return detail::make_shape(path_, points_, 3, corners);
  }

  const std::string& path_;
  const std::string& text_;
  std::size_t pos_ = 0;
  bool big_endian_ = false;
  std::size_t header_bytes_ = 4;
  int pieces_ = 0;
  std::size_t piece_offset_ = 0;
  long long n_points_ = 0, n_cells_ = 0;
  bool points_seen_ = false;
  std::vector<double> points_;
  std::vector<long long> connectivity_, offsets_, types_;
  long points_line_ = 0, connectivity_line_ = 0, offsets_line_ = 0, types_line_ = 0;
};

}  // namespace

Shape read_vtu(const std::string& path) {
  const std::string text = detail::read_file(path);
  return VtuReader(path, text).read();
}

namespace detail {
namespace {

/// One <Piece> of the frame's points (Float32 or Float64, as the block's precision) and its cells: the tetrahedra
/// (VTK_TETRA) of a tetrahedral mesh, else the triangles (VTK_TRIANGLE), all ASCII.
class VtuWriter : public FormatWriter {
 public:
  using FormatWriter::FormatWriter;

  void write_frame(FrameFile& file, const FrameBlock& block, int f) override {
    const FrameOutput& o = output_;
    const bool tets = o.tets.rows() > 0;
    const Eigen::MatrixXi& cells = tets ? o.tets : o.faces;
    const auto n_cells = static_cast<int>(cells.rows());
    const auto corners = static_cast<int>(cells.cols());
    const char* type = block.precision() == Precision::f32 ? "Float32" : "Float64";
    file.buffer += "<?xml version=\"1.0\"?>\n"
                   "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
                   "header_type=\"UInt64\">\n"
                   "  <UnstructuredGrid>\n"
                   "    <Piece NumberOfPoints=\"" +
                   std::to_string(o.n_vertices) + "\" NumberOfCells=\"" + std::to_string(n_cells) +
                   "\">\n"
                   "      <Points>\n"
                   "        <DataArray type=\"" +
                   type + "\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (int i = 0; i < o.n_vertices; ++i) vertex_line(file, "", block, f, i, o.dim);
    file.buffer += "        </DataArray>\n      </Points>\n      <Cells>\n"
                   "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
    for (int t = 0; t < n_cells; ++t) {
      for (int c = 0; c < corners; ++c) {
        if (c) file.buffer += ' ';
        file.buffer += std::to_string(cells(t, c));
      }
      file.buffer += '\n';
      file.flush(false);
    }
    file.buffer += "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    for (int t = 0; t < n_cells; ++t) {
      file.buffer += std::to_string(static_cast<long long>(t + 1) * corners);
      file.buffer += (t % 16 == 15 || t + 1 == n_cells) ? '\n' : ' ';
      file.flush(false);
    }
    file.buffer += "        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
    const char* code = tets ? "10" : "5";
    for (int t = 0; t < n_cells; ++t) {
      file.buffer += code;
      file.buffer += (t % 32 == 31 || t + 1 == n_cells) ? '\n' : ' ';
      file.flush(false);
    }
    file.buffer += "        </DataArray>\n      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  }
};

}  // namespace

std::unique_ptr<FormatWriter> make_vtu_writer(const FrameOutput& output) { return std::make_unique<VtuWriter>(output); }

}  // namespace detail
}  // namespace morphcl
