// TetGen's .node and .ele pair: the reader of its points and tetrahedra.
#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "io/parse.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl {
namespace {

using detail::fail_at;
using detail::fail_in;
using detail::integer_at;
using detail::LineCursor;
using detail::max_count;
using detail::next_tokens;
using detail::number_at;

/// The other file of the pair: x.node for x.ele and back, its extension in the case of the one given.
std::string partner_of(const std::string& path, bool is_node) {
  const std::size_t dot = path.rfind('.');
  const std::string ext = path.substr(dot + 1);
  const bool upper = !ext.empty() && std::all_of(ext.begin(), ext.end(), [](char c) { return c >= 'A' && c <= 'Z'; });
  const char* other = is_node ? (upper ? "ELE" : "ele") : (upper ? "NODE" : "node");
  return path.substr(0, dot + 1) + other;
}

/// The first line's values: the count, then up to `more` optional ones (defaults as given).
std::vector<long long> header(const std::string& path, LineCursor& lines, const std::string& text,
                              const std::vector<const char*>& names, const std::vector<long long>& defaults,
                              const std::vector<long long>& highest) {
  std::vector<std::string_view> tokens;
  std::string expected;
  for (const char* n : names) expected += (expected.empty() ? "" : " ") + std::string(n);
  if (!next_tokens(lines, tokens)) {
    if (detail::is_blank(text)) fail_in(path, "the file is empty");
    fail_in(path, "no header line: expected '" + expected + "'");
  }
  if (tokens.size() > names.size()) {
    fail_at(path, lines.number(),
            "expected the header '" + expected + "', found " + std::to_string(tokens.size()) + " values");
  }
  std::vector<long long> values = defaults;
  for (std::size_t k = 0; k < tokens.size(); ++k)
    values[k] = integer_at(path, lines.number(), tokens[k], names[k], 0, highest[k]);
  return values;
}

}  // namespace

Shape read_tetgen(const std::string& path) {
  const bool given_node = detail::lower_extension(path) == "node";
  const std::string node_path = given_node ? path : partner_of(path, false);
  const std::string ele_path = given_node ? partner_of(path, true) : path;
  std::error_code ec;
  const std::string& partner = given_node ? ele_path : node_path;
  if (!std::filesystem::exists(partner, ec)) {
    throw Error(Exit::no_input, path + ": its partner " + partner +
                                    " is missing (a TetGen mesh is a .node file of points and an .ele file of "
                                    "tetrahedra beside it)");
  }

  // The points.
  const std::string node_text = detail::read_file(node_path);
  LineCursor lines(node_text);
  const std::vector<long long> nh = header(node_path, lines, node_text,
                                           {"<points>", "<dimension>", "<attributes>", "<boundary markers>"},
                                           {0, 3, 0, 0}, {max_count, max_count, max_count, 1});
  const long long n_points = nh[0];
  if (n_points == 0) {
    fail_at(node_path, 1, "no points: the point count is 0 (points kept in a .poly file are not read)");
  }
  if (nh[1] != 3) {
    fail_at(node_path, 1, "dimension " + std::to_string(nh[1]) + ": a tetrahedral mesh is 3-D (dimension 3)");
  }
  const std::size_t per_point = 4 + static_cast<std::size_t>(nh[2]) + static_cast<std::size_t>(nh[3]);
  std::vector<std::string_view> tokens;
  std::vector<double> coords;
  coords.reserve(std::min<std::size_t>(static_cast<std::size_t>(n_points) * 3, node_text.size() / 2));
  long long base = 0;
  for (long long i = 0; i < n_points; ++i) {
    if (!next_tokens(lines, tokens)) {
      fail_at(node_path, lines.number(),
              "the file ends after " + std::to_string(i) + " of " + std::to_string(n_points) + " points");
    }
    if (tokens.size() != per_point) {
      fail_at(node_path, lines.number(),
              "expected " + std::to_string(per_point) + " values (number x y z, " + std::to_string(nh[2]) +
                  " attributes, " + std::to_string(nh[3]) + " boundary markers) for point " + std::to_string(i) +
                  ", found " + std::to_string(tokens.size()));
    }
    if (i == 0) {
      base = integer_at(node_path, lines.number(), tokens[0], "the first point's number (0 or 1)", 0, 1);
    } else {
      const long long number =
          integer_at(node_path, lines.number(), tokens[0], "the number of point " + std::to_string(i), 0, max_count);
      if (number != base + i) {
        fail_at(node_path, lines.number(),
                "point " + std::to_string(i) + " is numbered " + std::to_string(number) + ", expected " +
                    std::to_string(base + i) + " (points are numbered consecutively from the first's number)");
      }
    }
    const std::string what = "point " + std::to_string(base + i);
    for (std::size_t c = 1; c <= 3; ++c) coords.push_back(number_at(node_path, lines.number(), tokens[c], what));
    for (std::size_t c = 4; c < tokens.size(); ++c) {
      number_at(node_path, lines.number(), tokens[c], "an attribute or marker of " + what);
    }
  }
  if (next_tokens(lines, tokens)) {
    fail_at(node_path, lines.number(),
            "unexpected values after the last point (the header says " + std::to_string(n_points) + " points)");
  }

  // The tetrahedra, numbered as the points are.
  const std::string ele_text = detail::read_file(ele_path);
  LineCursor ele_lines(ele_text);
  const std::vector<long long> eh = header(ele_path, ele_lines, ele_text,
                                           {"<tetrahedra>", "<nodes per tetrahedron>", "<region attribute>"},
                                           {0, 4, 0}, {max_count, 10, max_count});
  const long long n_tets = eh[0];
  if (n_tets == 0) fail_at(ele_path, 1, "no tetrahedra: the tetrahedron count is 0");
  if (eh[1] != 4 && eh[1] != 10) {
    fail_at(ele_path, 1, std::to_string(eh[1]) + " nodes per tetrahedron: expected 4 (or 10, second order)");
  }
  const std::size_t per_tet = 1 + static_cast<std::size_t>(eh[1]) + static_cast<std::size_t>(eh[2]);
  std::vector<int> corners;
  corners.reserve(std::min<std::size_t>(static_cast<std::size_t>(n_tets) * 4, ele_text.size() / 2));
  for (long long t = 0; t < n_tets; ++t) {
    const std::string what = "tetrahedron " + std::to_string(t);
    if (!next_tokens(ele_lines, tokens)) {
      fail_at(ele_path, ele_lines.number(),
              "the file ends after " + std::to_string(t) + " of " + std::to_string(n_tets) + " tetrahedra");
    }
    if (tokens.size() != per_tet) {
      fail_at(ele_path, ele_lines.number(),
              "expected " + std::to_string(per_tet) + " values (number, " + std::to_string(eh[1]) + " nodes, " +
                  std::to_string(eh[2]) + " attributes) for " + what + ", found " + std::to_string(tokens.size()));
    }
    integer_at(ele_path, ele_lines.number(), tokens[0], "the number of " + what, 0, max_count);
    int vertices[4];
    for (int c = 0; c < 4; ++c) {
      long long index = 0;
      if (!detail::parse_integer(tokens[1 + static_cast<std::size_t>(c)], index) || index < base ||
          index >= base + n_points) {
        fail_at(ele_path, ele_lines.number(),
                "node " + detail::quote_token(tokens[1 + static_cast<std::size_t>(c)]) + " of " + what +
                    " is not a point of " + node_path + " (" + std::to_string(base) + ".." +
                    std::to_string(base + n_points - 1) + ")");
      }
      vertices[c] = static_cast<int>(index - base);
    }
    for (std::size_t k = 5; k < tokens.size(); ++k) {
      number_at(ele_path, ele_lines.number(), tokens[k], "a node or attribute of " + what);
    }
    const int repeated = detail::repeated_corner(vertices);
    if (repeated >= 0) {
      fail_at(ele_path, ele_lines.number(), what + " names point " + std::to_string(repeated + base) + " twice");
    }
    corners.insert(corners.end(), vertices, vertices + 4);
  }
  if (next_tokens(ele_lines, tokens)) {
    fail_at(ele_path, ele_lines.number(),
            "unexpected values after the last tetrahedron (the header says " + std::to_string(n_tets) +
                " tetrahedra)");
  }
  return detail::make_tet_shape(path, coords, corners);
}

}  // namespace morphcl
