// OBJ: the shape reader (a strict pass of our own, which tinyobjloader must agree with in the tests and under the
// fuzzer) and the frame writer ("v" lines, "vn" lines with normals, and triangles).
#include <algorithm>
#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "io/format_writer.hpp"
#include "io/parse.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl {
namespace {

using detail::append_fan;
using detail::fail_at;
using detail::fail_in;
using detail::LineCursor;
using detail::make_shape;
using detail::parse_integer;
using detail::quote_token;
using detail::read_file;
using detail::split;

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

/// A line's first token (as split() would give it), or "" for a blank line.
std::string_view first_token(std::string_view line) {
  std::size_t start = 0;
  while (start < line.size() && (line[start] == ' ' || line[start] == '\t')) ++start;
  std::size_t end = start;
  while (end < line.size() && line[end] != ' ' && line[end] != '\t') ++end;
  return line.substr(start, end - start);
}

}  // namespace

Shape read_obj(const std::string& path) {
  std::string text = read_file(path);
  std::vector<std::string_view> tokens;
  std::string_view line;

  // Positive indices may refer to vertices defined further down, so the vertex count is needed first; only each
  // line's first token is needed for it.
  long long total_vertices = 0, total_faces = 0;
  for (LineCursor lines(text); lines.next(line);) {
    const std::string_view first = first_token(line);
    if (first == "v") ++total_vertices;
    if (first == "f") ++total_faces;
  }

  std::vector<double> coords;
  std::vector<int> corners;        // every face's corners, 0-based, in file order
  std::vector<int> corner_counts;  // corners of each face
  // Room for what the counts promise (triangles), no more than the text can hold (a number or a corner takes two
  // characters at least), so a file of bare 'v' or 'f' lines cannot make it reserve much more than its own size.
  const auto room = [&](long long wanted) {
    return static_cast<std::size_t>(std::min<long long>(wanted, static_cast<long long>(text.size() / 2)));
  };
  coords.reserve(room(total_vertices * 3));
  corners.reserve(room(total_faces * 3));
  corner_counts.reserve(room(total_faces));
  std::vector<int> line_points;    // every 'l' element's vertices, 0-based, in file order
  std::vector<int> line_counts;    // vertices of each 'l' element
  long long defined = 0;
  // 2-D vertices ('v x y', a skeleton's only): every 'v' line of the file then has two numbers. 0: not known yet.
  int vertex_dim = 0;
  long first_vertex_line = 0;
  LineCursor lines(text);
  while (lines.next(line)) {
    split(line, tokens);
    if (tokens.empty()) continue;
    if (tokens[0] == "v") {
      const std::size_t n = tokens.size() - 1;
      if (n != 2 && n != 3 && n != 4 && n != 6 && n != 7) {
        fail_at(path, lines.number(),
                "expected 3 numbers after 'v' (x y z, optionally w or r g b; or x y for a 2-D skeleton), found " +
                    std::to_string(n));
      }
      const int this_dim = n == 2 ? 2 : 3;
      if (vertex_dim == 0) {
        vertex_dim = this_dim;
        first_vertex_line = lines.number();
      } else if (this_dim != vertex_dim) {
        fail_at(path, lines.number(),
                "a " + std::to_string(this_dim) + "-D vertex ('v' with " + std::to_string(n) +
                    " numbers) after the " + std::to_string(vertex_dim) + "-D vertices from line " +
                    std::to_string(first_vertex_line) + ": every vertex of a file has the same dimension");
      }
      for (std::size_t k = 1; k <= n; ++k) {
        double value = 0.0;
        const detail::Parsed parsed = detail::parse_double(tokens[k], value);
        if (parsed != detail::Parsed::ok) {
          static const char* const names[] = {"x", "y", "z"};
          const std::string what = k <= 3 ? std::string("vertex ") + names[k - 1] : "a vertex's w or colour";
          fail_at(path, lines.number(), detail::number_problem(parsed, tokens[k], what));
        }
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
    } else if (tokens[0] == "l") {
      // A polyline of segments between consecutive vertices: "l 1 2 3" is the segments (1 2) and (2 3).
      const std::size_t n = tokens.size() - 1;
      if (n < 2) fail_at(path, lines.number(), "expected at least 2 vertices after 'l', found " + std::to_string(n));
      for (std::size_t k = 1; k <= n; ++k) {
        long long index = 0;
        const std::string_view token = tokens[k];
        const std::size_t slash = token.find('/');
        long long texture = 0;
        if (!parse_integer(token.substr(0, slash), index) || index == 0 ||
            (slash != std::string_view::npos && (!parse_integer(token.substr(slash + 1), texture) || texture == 0)))
          fail_at(path, lines.number(),
                  "expected a line vertex like 7 or 7/2 (non-zero indices), found " + quote_token(token));
        const long long resolved = index > 0 ? index - 1 : defined + index;
        if ((index > 0 && resolved >= total_vertices) || (index < 0 && resolved < 0))
          fail_at(path, lines.number(),
                  "vertex index " + std::to_string(index) + " is out of range: " +
                      (index > 0 ? "the file has " + std::to_string(total_vertices) + " vertices"
                                 : std::to_string(defined) + " vertices are defined before this line"));
        if (k > 1 && static_cast<int>(resolved) == line_points.back())
          fail_at(path, lines.number(),
                  "the segment from vertex " + std::to_string(resolved + 1) + " to itself has no length");
        line_points.push_back(static_cast<int>(resolved));
      }
      line_counts.push_back(static_cast<int>(n));
    }
  }
  if (defined == 0) detail::fail_no_vertices(path, text, "expected 'v x y z' lines");
  if (defined > detail::max_count) fail_in(path, "too many vertices");
  if (corner_counts.empty() && line_counts.empty()) detail::fail_no_faces(path, "'f' lines, or 'l' lines for a skeleton");
  if (vertex_dim == 2 && !corner_counts.empty())
    fail_in(path, "2-D vertices ('v x y', from line " + std::to_string(first_vertex_line) +
                      ") with 'f' faces: a mesh's vertices need x y z; 2-D vertices make a skeleton of 'l' lines");

  // A file of 'l' elements alone is a skeleton (2-D or 3-D), all of whose parts our pass has read; in a file with
  // faces they are a mesh's loose edges, left out.
  if (corner_counts.empty()) {
    Shape skeleton = make_shape(path, coords, vertex_dim, {});
    skeleton.E.resize(static_cast<Eigen::Index>(line_points.size() - line_counts.size()), 2);
    Eigen::Index e = 0;
    std::size_t at = 0;
    for (const int count : line_counts) {
      for (int k = 0; k + 1 < count; ++k, ++e) {
        skeleton.E(e, 0) = line_points[at + static_cast<std::size_t>(k)];
        skeleton.E(e, 1) = line_points[at + static_cast<std::size_t>(k) + 1];
      }
      at += static_cast<std::size_t>(count);
    }
    return skeleton;
  }

  // The text is not needed any more; a file of triangles alone has its corners as its triangles.
  std::string().swap(text);
  std::vector<int> triangles;
  if (corners.size() == 3 * corner_counts.size()) {
    triangles.swap(corners);
  } else {
    triangles.reserve(3 * (corners.size() - 2 * corner_counts.size()));
    std::size_t corner = 0;
    for (const int count : corner_counts) {
      append_fan(triangles, corners.data() + corner, static_cast<std::size_t>(count));
      corner += static_cast<std::size_t>(count);
    }
  }
  return make_shape(path, coords, 3, triangles);
}

namespace detail {
namespace {

class ObjWriter : public FormatWriter {
 public:
  using FormatWriter::FormatWriter;

  void write_frame(FrameFile& file, const FrameBlock& block, int f) override {
    const FrameOutput& o = output_;
    const Precision precision = block.precision();
    const auto normal_line = [&](int i) {
      file.buffer += "vn ";
      for (int c = 0; c < 3; ++c) {
        if (c) file.buffer += ' ';
        append_number(file.buffer, block.normal_at(f, i, c), precision);
      }
      file.buffer += '\n';
      file.flush(false);
    };
    // With normals, every corner names its vertex's normal, which has the vertex's index.
    const auto face_line_with_normals = [&](int t) {
      file.buffer += "f ";
      for (int c = 0; c < 3; ++c) {
        if (c) file.buffer += ' ';
        const std::string index = std::to_string(o.faces(t, c) + 1);
        file.buffer += index + "//" + index;
      }
      file.buffer += '\n';
      file.flush(false);
    };

    const int n_faces = static_cast<int>(o.faces.rows());
    // OBJ vertices have three coordinates: a 2-D skeleton's frames get z = 0.
    for (int i = 0; i < o.n_vertices; ++i) vertex_line(file, "v ", block, f, i, o.dim, 3);
    if (o.spec.normals) {
      for (int i = 0; i < o.n_vertices; ++i) normal_line(i);
      for (int t = 0; t < n_faces; ++t) face_line_with_normals(t);
    } else {
      for (int t = 0; t < n_faces; ++t) face_line(file, "f ", o.faces, t, 1);
    }
    for (Eigen::Index e = 0; e < o.segments.rows(); ++e) {
      file.buffer += "l " + std::to_string(o.segments(e, 0) + 1) + ' ' + std::to_string(o.segments(e, 1) + 1) + '\n';
      file.flush(false);
    }
  }
};

}  // namespace

std::unique_ptr<FormatWriter> make_obj_writer(const FrameOutput& output) { return std::make_unique<ObjWriter>(output); }

}  // namespace detail
}  // namespace morphcl
