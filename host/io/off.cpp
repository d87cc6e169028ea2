// OFF: the shape reader (counts, vertices, faces of any corner count with optional colours) and the frame writer.
#include <algorithm>
#include <cstddef>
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
using detail::fail_in;
using detail::integer_at;
using detail::is_blank;
using detail::LineCursor;
using detail::make_shape;
using detail::max_count;
using detail::next_tokens;
using detail::number_at;
using detail::parse_integer;
using detail::quote_token;
using detail::read_file;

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
  if (n_faces == 0) detail::fail_no_faces(path, "the face count is 0");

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

namespace detail {
namespace {

class OffWriter : public FormatWriter {
 public:
  using FormatWriter::FormatWriter;

  void write_frame(FrameFile& file, const FrameBlock& block, int f) override {
    const FrameOutput& o = output_;
    const int n_faces = static_cast<int>(o.faces.rows());
    file.buffer += "OFF\n" + std::to_string(o.n_vertices) + " " + std::to_string(n_faces) + " 0\n";
    for (int i = 0; i < o.n_vertices; ++i) vertex_line(file, "", block, f, i, o.dim);
    for (int t = 0; t < n_faces; ++t) face_line(file, "3 ", o.faces, t, 0);
  }
};

}  // namespace

std::unique_ptr<FormatWriter> make_off_writer(const FrameOutput& output) { return std::make_unique<OffWriter>(output); }

}  // namespace detail
}  // namespace morphcl
