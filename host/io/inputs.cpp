// Inputs other than the shapes' own formats: read_shape and read_frames, which pick a reader by extension, the
// check that shapes correspond, and the per-vertex and per-frame text files (masks, vertex indices, weights).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "io/parse.hpp"
#include "morphcl/io/io.hpp"
#include "morphcl/parallel_rows.hpp"

namespace morphcl {

using detail::fail_at;
using detail::fail_in;
using detail::is_blank;
using detail::LineCursor;
using detail::next_tokens;
using detail::number_at;
using detail::quote_token;
using detail::read_file;

namespace {
constexpr const char* kShapeExtensions = ".obj, .off, .ply, .txt, .xy, .msh, .mesh, .node/.ele or .vtu";
}  // namespace

Shape read_shape(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw Error(Exit::no_input, path + ": is a folder, expected a shape file (" + kShapeExtensions + ")");
  const std::string ext = detail::lower_extension(path);
  if (ext == "obj") return read_obj(path);
  if (ext == "off") return read_off(path);
  if (ext == "ply") return read_ply(path);
  if (ext == "txt" || ext == "xy") return read_polygon(path);
  if (ext == "msh") return read_msh(path);
  if (ext == "mesh") return read_medit(path);
  if (ext == "node" || ext == "ele") return read_tetgen(path);
  if (ext == "vtu") return read_vtu(path);
  const std::string found = ext.empty() ? std::string("no extension") : "the extension ." + ext;
  throw Error(Exit::usage,
              path + ": unknown shape file type (" + found + "): expected " + kShapeExtensions);
}

std::vector<Shape> read_shapes(const std::vector<std::string>& paths, int at_once) {
  std::vector<Shape> shapes(paths.size());
  const auto n = static_cast<Eigen::Index>(paths.size());
  const int threads = static_cast<int>(std::min<Eigen::Index>(std::clamp(at_once, 1, host_threads()), n));
  // Contiguous runs of the paths, one per thread; a read costs far more than starting a thread (columns: as a pass
  // over 10^6 values). The first run to fail holds the first failing path, and its first failure is thrown.
  constexpr Eigen::Index kReadWork = 1000000;
  parallel_rows(n, kReadWork, threads, [&](Eigen::Index begin, Eigen::Index end, int) {
    for (Eigen::Index k = begin; k < end; ++k)
      shapes[static_cast<std::size_t>(k)] = read_shape(paths[static_cast<std::size_t>(k)]);
  });
#ifdef __GLIBC__
  // The other threads' reading buffers went back to their own malloc arenas, which keep the pages (90 MiB for a
  // 78 MB OBJ); the process's peak would carry them.
  if (threads > 1) malloc_trim(0);
#endif
  return shapes;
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
    if (shape.n_segments() != first.n_segments()) {
      fail("has " + std::to_string(shape.n_segments()) + " segments, " + first.source + " has " +
           std::to_string(first.n_segments()));
    }
    for (int e = 0; e < shape.n_segments(); ++e) {
      if (shape.E.row(e) == first.E.row(e)) continue;
      fail("segment " + std::to_string(e) + " is (" + std::to_string(shape.E(e, 0)) + " " +
           std::to_string(shape.E(e, 1)) + "), " + first.source + "'s segment " + std::to_string(e) + " is (" +
           std::to_string(first.E(e, 0)) + " " + std::to_string(first.E(e, 1)) +
           ") (segments and vertices counted from 0)");
    }
    if (shape.n_tets() != first.n_tets()) {
      fail("has " + std::to_string(shape.n_tets()) + " tetrahedra, " + first.source + " has " +
           std::to_string(first.n_tets()));
    }
    for (int t = 0; t < shape.n_tets(); ++t) {
      if (shape.T.row(t) == first.T.row(t)) continue;
      const auto text = [](const Shape& of, int tet) {
        std::string out = "(";
        for (int c = 0; c < 4; ++c) out += (c ? " " : "") + std::to_string(of.T(tet, c));
        return out + ")";
      };
      fail("tetrahedron " + std::to_string(t) + " is " + text(shape, t) + ", " + first.source + "'s tetrahedron " +
           std::to_string(t) + " is " + text(first, t) + " (tetrahedra and vertices counted from 0)");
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

FrameData read_frames(const std::string& path) {
  const std::string ext = detail::lower_extension(path);
  if (ext == "pc2") return read_pc2(path);
  if (ext == "mdd") return read_mdd(path);
  if (ext == "usda") return read_usda(path);
  if (ext == "glb") return read_glb(path);
  if (ext == "npy") return read_npy(path);
  throw Error(Exit::usage,
              path + ": unknown animation extension '" + ext + "' (expected .pc2, .mdd, .usda, .glb or .npy)");
}

}  // namespace morphcl
