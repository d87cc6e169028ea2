// MEDIT .mesh (ASCII): the reader of its vertices and tetrahedra.
#include <algorithm>
#include <cctype>
#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "io/parse.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl {
namespace {

using detail::fail_at;
using detail::fail_in;
using detail::integer_at;
using detail::max_count;
using detail::number_at;
using detail::quote_token;

/// The sections that are left out, by the number of values of one entry (in 3-D); any other keyword is followed by a
/// count and that many lines.
struct Section {
  const char* name;  ///< in lowercase
  int values;
};
constexpr Section kSkipped[] = {
    {"edges", 3},
    {"triangles", 4},
    {"quadrilaterals", 5},
    {"pyramids", 6},
    {"prisms", 7},
    {"hexahedra", 9},
    {"corners", 1},
    {"ridges", 1},
    {"requiredvertices", 1},
    {"requirededges", 1},
    {"requiredtriangles", 1},
    {"requiredquadrilaterals", 1},
    {"requiredtetrahedra", 1},
    {"normals", 3},
    {"tangents", 3},
    {"normalatvertices", 2},
    {"tangentatvertices", 2},
    {"tangentatedges", 3},
    {"normalattrianglevertices", 3},
    {"normalatquadrilateralvertices", 3},
};

/// The file as a stream of tokens across lines ('#' comments removed), each with its line.
class Tokens {
 public:
  explicit Tokens(const std::string& text) : lines_(text) {}

  bool next(std::string_view& token) {
    while (k_ >= tokens_.size()) {
      if (!detail::next_tokens(lines_, tokens_)) return false;
      k_ = 0;
      line_ = lines_.number();
    }
    token = tokens_[k_++];
    return true;
  }
  /// Leaves out what is left of the current line.
  void drop_line() { k_ = tokens_.size(); }
  /// Leaves out the next n lines with content; false if the text ends first.
  bool skip_lines(long long n) {
    drop_line();
    for (long long i = 0; i < n; ++i) {
      if (!detail::next_tokens(lines_, tokens_)) return false;
      line_ = lines_.number();
      k_ = tokens_.size();
    }
    return true;
  }
  long line() const { return line_; }

 private:
  detail::LineCursor lines_;
  std::vector<std::string_view> tokens_;
  std::size_t k_ = 0;
  long line_ = 0;
};

std::string lower(std::string_view token) {
  std::string out(token);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

class MeditReader {
 public:
  MeditReader(const std::string& path, const std::string& text) : path_(path), text_(text), tokens_(text) {}

  Shape read() {
    std::string_view token;
    if (!tokens_.next(token)) {
      if (detail::is_blank(text_)) fail_in(path_, "the file is empty");
      fail_in(path_, "no MeshVersionFormatted: expected a MEDIT .mesh file");
    }
    if (lower(token) != "meshversionformatted") {
      fail("expected MeshVersionFormatted first, found " + quote_token(token) +
           (lower(token) == "meshversionunformatted" ? " (a binary mesh, which morphcl does not read)" : ""));
    }
    integer("the MeshVersionFormatted version", 1, 4);
    // Reading stops at End; a file without one (some writers leave it out) is taken as it is.
    while (tokens_.next(token)) {
      const std::string keyword = lower(token);
      if (keyword == "end") break;
      if (keyword == "dimension") {
        const long long dim = integer("the dimension", 1, max_count);
        if (dim != 3) fail("Dimension " + std::to_string(dim) + ": a tetrahedral mesh is 3-D (Dimension 3)");
        dimension_seen_ = true;
      } else if (keyword == "vertices") {
        vertices();
      } else if (keyword == "tetrahedra") {
        tetrahedra();
      } else if (keyword == "meshversionformatted") {
        fail("a second MeshVersionFormatted");
      } else {
        skip(token, keyword);
      }
    }
    if (!vertices_seen_) fail_in(path_, "no Vertices section");
    if (corners_.empty()) {
      fail_in(path_, "no tetrahedra: the file has no Tetrahedra section, or it is empty (a surface mesh belongs in "
                     ".obj, .off or .ply)");
    }
    const long long n_vertices = static_cast<long long>(coords_.size() / 3);
    std::vector<int> corners(corners_.size());
    for (std::size_t t = 0; t < corners_.size() / 4; ++t) {
      const std::string what = "tetrahedron " + std::to_string(t);
      for (int c = 0; c < 4; ++c) {
        const long long index = corners_[t * 4 + static_cast<std::size_t>(c)];
        if (index < 1 || index > n_vertices) {
          fail_at(path_, tet_lines_[t],
                  "vertex " + std::to_string(index) + " of " + what + " is out of range 1.." +
                      std::to_string(n_vertices) + " (MEDIT counts vertices from 1)");
        }
        corners[t * 4 + static_cast<std::size_t>(c)] = static_cast<int>(index - 1);
      }
      const int repeated = detail::repeated_corner(&corners[t * 4]);
      if (repeated >= 0) {
        fail_at(path_, tet_lines_[t], what + " names vertex " + std::to_string(repeated + 1) + " twice");
      }
    }
    return detail::make_tet_shape(path_, coords_, corners);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { fail_at(path_, tokens_.line(), what); }

  std::string_view value(const std::string& what) {
    std::string_view token;
    if (!tokens_.next(token)) fail_at(path_, tokens_.line(), "the file ends before " + what);
    return token;
  }
  long long integer(const std::string& what, long long lowest, long long highest) {
    const std::string_view token = value(what);
    return integer_at(path_, tokens_.line(), token, what, lowest, highest);
  }

  void vertices() {
    if (!dimension_seen_) fail("Vertices before Dimension: expected 'Dimension 3' first");
    if (vertices_seen_) fail("a second Vertices section");
    vertices_seen_ = true;
    const long long n = integer("the vertex count", 0, max_count);
    coords_.reserve(std::min<std::size_t>(static_cast<std::size_t>(n) * 3, text_.size() / 2));
    for (long long i = 0; i < n; ++i) {
      const std::string what = "vertex " + std::to_string(i + 1) + " of " + std::to_string(n);
      for (int c = 0; c < 3; ++c) {
        const std::string_view token = value("the coordinates of " + what);
        coords_.push_back(number_at(path_, tokens_.line(), token, what));
      }
      integer("the reference of " + what, std::numeric_limits<long long>::min(), std::numeric_limits<long long>::max());
    }
  }

  void tetrahedra() {
    const long long n = integer("the tetrahedron count", 0, max_count);
    for (long long t = 0; t < n; ++t) {
      const std::string what = "tetrahedron " + std::to_string(tet_lines_.size());
      for (int c = 0; c < 4; ++c) {
        const std::string_view token = value("the vertices of " + what);
        long long index = 0;
        if (!detail::parse_integer(token, index)) {
          fail("expected a vertex index for " + what + ", found " + quote_token(token));
        }
        corners_.push_back(index);
      }
      tet_lines_.push_back(tokens_.line());
      integer("the reference of " + what, std::numeric_limits<long long>::min(),
              std::numeric_limits<long long>::max());
    }
  }

  void skip(std::string_view token, const std::string& keyword) {
    for (const Section& section : kSkipped) {
      if (keyword != section.name) continue;
      const long long n = integer("the entry count of " + std::string(token), 0, max_count);
      for (long long k = 0; k < n * section.values; ++k) value("entry " + std::to_string(k / section.values + 1) +
                                                               " of " + std::string(token));
      return;
    }
    // Another keyword (Identifier, Geometry, a solver's own section): a count and that many lines, or a value.
    const long line = tokens_.line();
    std::string_view next;
    if (!tokens_.next(next)) fail_at(path_, line, "the file ends after " + quote_token(token));
    long long n = 0;
    if (detail::parse_integer(next, n) && n >= 0) {
      if (!tokens_.skip_lines(n)) {
        fail_at(path_, tokens_.line(), "the file ends inside the section " + quote_token(token) + " of " +
                                           std::to_string(n) + " lines (line " + std::to_string(line) + ")");
      }
    } else {
      tokens_.drop_line();
    }
  }

  const std::string& path_;
  const std::string& text_;
  Tokens tokens_;
  bool dimension_seen_ = false;
  bool vertices_seen_ = false;
  std::vector<double> coords_;
  std::vector<long long> corners_;  ///< 1-based, checked once every vertex is known
  std::vector<long> tet_lines_;
};

}  // namespace

Shape read_medit(const std::string& path) {
  const std::string text = detail::read_file(path);
  return MeditReader(path, text).read();
}

}  // namespace morphcl
