#pragma once
// What the I/O tests (test_io_*.cpp) share: a temporary directory per test, a matcher of Errors, a test mesh and PLY
// files made of it, frames that move and writers fed in blocks, random shapes and frames for the animation formats.
// Each test file includes it first and uses its names unqualified.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/io/io.hpp"
#include "test_skip.hpp"
#include "test_tempdir.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using morphcl::Error;
using morphcl::Exit;
using morphcl::FrameFormat;
using morphcl::Shape;
using morphcl_test::read_bytes;
using morphcl_test::require_error;
using morphcl_test::skip;
using morphcl_test::test_seed;

namespace morphcl_io_test {

// A directory of its own per test.
struct TempDir : morphcl_test::TempDir {
  TempDir() : morphcl_test::TempDir("io") {}
};

/// Matches a morphcl::Error with the given code whose message contains every one of `parts`.
class ErrorMatcher : public Catch::MatcherBase<Error> {
 public:
  ErrorMatcher(Exit code, std::vector<std::string> parts) : code_(code), parts_(std::move(parts)) {}
  bool match(const Error& error) const override {
    actual_ = std::to_string(error.exit_code()) + " \"" + error.what() + "\"";
    if (error.code() != code_) return false;
    for (const std::string& part : parts_) {
      if (std::string(error.what()).find(part) == std::string::npos) return false;
    }
    return true;
  }
  std::string describe() const override {
    std::string text = "is an Error with code " + std::to_string(static_cast<int>(code_)) + " containing";
    for (const std::string& part : parts_) text += " \"" + part + "\"";
    return text + " (got " + actual_ + ")";
  }

 private:
  Exit code_;
  std::vector<std::string> parts_;
  mutable std::string actual_;
};

inline ErrorMatcher fails_with(Exit code, std::vector<std::string> parts) {
  return ErrorMatcher(code, std::move(parts));
}

#define REQUIRE_ERROR(expr, code, ...) REQUIRE_THROWS_MATCHES(expr, Error, fails_with(code, {__VA_ARGS__}))

inline std::string at(const std::string& path, int line) { return path + ":" + std::to_string(line) + ":"; }

// -------------------------------------------------------------------------------------------- a test mesh

/// A square pyramid: the base is a quad (split into a fan), the sides are triangles.
struct Mesh {
  std::vector<std::array<double, 3>> vertices{
      {0.0, 0.0, 0.0}, {1.5, 0.0, -0.25}, {1.5, 1.0, 0.0}, {0.0, 1.0, 0.125}, {0.75, 0.5, 1.25}};
  std::vector<std::vector<int>> faces{{0, 3, 2, 1}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};

  Eigen::MatrixXd V() const {
    Eigen::MatrixXd v(static_cast<Eigen::Index>(vertices.size()), 3);
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      for (int c = 0; c < 3; ++c) v(static_cast<Eigen::Index>(i), c) = vertices[i][static_cast<std::size_t>(c)];
    }
    return v;
  }
  Eigen::MatrixXi F() const {
    std::vector<int> triangles;
    for (const auto& face : faces) {
      for (std::size_t k = 1; k + 1 < face.size(); ++k)
        triangles.insert(triangles.end(), {face[0], face[k], face[k + 1]});
    }
    Eigen::MatrixXi f(static_cast<Eigen::Index>(triangles.size() / 3), 3);
    for (Eigen::Index t = 0; t < f.rows(); ++t) {
      for (int c = 0; c < 3; ++c) f(t, c) = triangles[static_cast<std::size_t>(t * 3 + c)];
    }
    return f;
  }
  Shape shape(const std::string& source) const {
    Shape s;
    s.V = V();
    s.F = F();
    s.source = source;
    return s;
  }

  std::string obj() const {
    std::ostringstream out;
    out.precision(17);
    for (const auto& v : vertices) out << "v " << v[0] << ' ' << v[1] << ' ' << v[2] << '\n';
    for (const auto& face : faces) {
      out << 'f';
      for (const int i : face) out << ' ' << i + 1;
      out << '\n';
    }
    return out.str();
  }
  std::string off() const {
    std::ostringstream out;
    out.precision(17);
    out << "OFF\n" << vertices.size() << ' ' << faces.size() << " 0\n";
    for (const auto& v : vertices) out << v[0] << ' ' << v[1] << ' ' << v[2] << '\n';
    for (const auto& face : faces) {
      out << face.size();
      for (const int i : face) out << ' ' << i;
      out << '\n';
    }
    return out.str();
  }
};

// -------------------------------------------------------------------------------------------- PLY builder

/// One property of a PLY element; a list when count_type is set.
struct PlyProp {
  std::string type;
  std::string name;
  std::string count_type;
};

/// A PLY element with its rows: one vector of values per property (one value for a scalar, the items for a list).
struct PlyElem {
  std::string name;
  std::vector<PlyProp> props;
  std::vector<std::vector<std::vector<double>>> rows;
};

inline void append_binary(std::string& out, const std::string& type, double value) {
  const auto put = [&](auto typed) {
    char bytes[sizeof typed];
    std::memcpy(bytes, &typed, sizeof typed);
    out.append(bytes, sizeof typed);  // the PLY tests REQUIRE a little-endian host
  };
  if (type == "char" || type == "int8") {
    put(static_cast<std::int8_t>(value));
  } else if (type == "uchar" || type == "uint8") {
    put(static_cast<std::uint8_t>(value));
  } else if (type == "short" || type == "int16") {
    put(static_cast<std::int16_t>(value));
  } else if (type == "ushort" || type == "uint16") {
    put(static_cast<std::uint16_t>(value));
  } else if (type == "int" || type == "int32") {
    put(static_cast<std::int32_t>(value));
  } else if (type == "uint" || type == "uint32") {
    put(static_cast<std::uint32_t>(value));
  } else if (type == "float" || type == "float32") {
    put(static_cast<float>(value));
  } else if (type == "double" || type == "float64") {
    put(value);
  } else {
    FAIL("unknown type " << type);
  }
}

inline std::string ply_header(const std::string& format, const std::vector<PlyElem>& elements) {
  std::string out = "ply\nformat " + format + " 1.0\ncomment made by test_io\nobj_info nothing\n";
  for (const PlyElem& element : elements) {
    out += "element " + element.name + " " + std::to_string(element.rows.size()) + "\n";
    for (const PlyProp& p : element.props) {
      out += p.count_type.empty() ? "property " + p.type + " " + p.name + "\n"
                                  : "property list " + p.count_type + " " + p.type + " " + p.name + "\n";
    }
  }
  return out + "end_header\n";
}

inline std::string ply_file(bool binary, const std::vector<PlyElem>& elements) {
  std::string out = ply_header(binary ? "binary_little_endian" : "ascii", elements);
  std::ostringstream text;
  text.precision(17);
  for (const PlyElem& element : elements) {
    for (const auto& row : element.rows) {
      for (std::size_t p = 0; p < element.props.size(); ++p) {
        const PlyProp& prop = element.props[p];
        if (!prop.count_type.empty()) {
          if (binary) append_binary(out, prop.count_type, static_cast<double>(row[p].size()));
          text << row[p].size() << ' ';
        }
        for (const double value : row[p]) {
          if (binary) append_binary(out, prop.type, value);
          text << value << ' ';
        }
      }
      text << '\n';
    }
  }
  return binary ? out : out + text.str();
}

/// The test mesh with extra properties and elements a reader has to skip.
inline std::vector<PlyElem> mesh_elements(const Mesh& mesh, const std::string& coord_type = "float",
                                   const std::string& count_type = "uchar", const std::string& index_type = "int") {
  PlyElem vertex{
      "vertex", {{coord_type, "x", ""}, {coord_type, "y", ""}, {"uchar", "red", ""}, {coord_type, "z", ""}}, {}};
  for (const auto& v : mesh.vertices) vertex.rows.push_back({{v[0]}, {v[1]}, {200}, {v[2]}});
  PlyElem material{"material", {{"float", "shine", ""}, {"short", "id", ""}}, {{{0.5}, {3}}, {{0.25}, {-4}}}};
  PlyElem edge{"edge", {{"int", "pair", "uchar"}, {"char", "crease", ""}}, {{{0, 1}, {1}}, {{1, 2, 3}, {-1}}}};
  PlyElem face{"face", {{"ushort", "flags", ""}, {index_type, "vertex_indices", count_type}}, {}};
  for (const auto& f : mesh.faces) face.rows.push_back({{7}, std::vector<double>(f.begin(), f.end())});
  return {vertex, material, face, edge};
}

inline std::size_t header_size(const std::string& ply) {
  return ply.find("end_header\n") + std::strlen("end_header\n");
}

inline void require_same_mesh(const Shape& shape, const Mesh& mesh) {
  REQUIRE(shape.dim() == 3);
  REQUIRE(shape.V == mesh.V());
  REQUIRE(shape.F == mesh.F());
}

inline bool little_endian_host() {
  const std::uint16_t probe = 1;
  unsigned char first = 0;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

/// Frames of a shape that move every vertex by amounts with many significant digits.
template <typename T>
std::vector<T> moving_frames(const Shape& shape, int n_frames) {
  std::vector<T> values;
  for (int f = 0; f < n_frames; ++f) {
    for (int i = 0; i < shape.n_vertices(); ++i) {
      for (int c = 0; c < shape.dim(); ++c) {
        values.push_back(static_cast<T>(shape.V(i, c) + std::sin(1.0 + f * 0.7 + i * 0.3 + c) / 3.0));
      }
    }
  }
  return values;
}

/// Feeds the frames to the writer in blocks of `block_size` frames.
template <typename T>
void write_in_blocks(morphcl::FrameWriter& writer, const std::vector<T>& values, const Shape& shape, int n_frames,
                     int block_size, int stop_after = -1) {
  const std::size_t per_frame = static_cast<std::size_t>(shape.n_vertices()) * shape.dim();
  for (int first = 0; first < n_frames; first += block_size) {
    if (stop_after >= 0 && first >= stop_after) return;
    morphcl::FrameBlock block;
    block.first_frame = first;
    block.n_frames = std::min(block_size, n_frames - first);
    block.n_vertices = shape.n_vertices();
    block.dim = shape.dim();
    const T* data = values.data() + static_cast<std::size_t>(first) * per_frame;
    if constexpr (std::is_same_v<T, float>) {
      block.f32 = data;
    } else {
      block.f64 = data;
    }
    writer.write(block);
  }
}

inline bool no_part_files(const TempDir& dir) {
  for (const std::string& name : dir.list()) {
    if (name.find(".part") != std::string::npos) return false;
  }
  return true;
}

/// The files of `dir` whose names start with `stem` + ".part-": the temporaries of that output.
inline std::vector<std::string> parts_of(const TempDir& dir, const std::string& stem) {
  std::vector<std::string> found;
  for (const std::string& name : dir.list())
    if (name.rfind(stem + ".part-", 0) == 0) found.push_back(name);
  return found;
}

template <typename T>
void check_round_trip(const std::string& format, const Shape& shape) {
  TempDir dir;
  constexpr int n_frames = 5;
  const std::vector<T> values = moving_frames<T>(shape, n_frames);
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("out"), format, "s", shape, n_frames);
  std::vector<std::string> paths;
  {
    morphcl::FrameWriter writer(spec, shape, n_frames);
    write_in_blocks(writer, values, shape, n_frames, 2);
    paths = writer.finish();
  }
  REQUIRE(paths.size() == static_cast<std::size_t>(n_frames));
  REQUIRE(no_part_files(dir));
  REQUIRE(dir.list().size() == static_cast<std::size_t>(n_frames));
  for (int f = 0; f < n_frames; ++f) {
    INFO("frame " << f << " in " << paths[static_cast<std::size_t>(f)]);
    REQUIRE(paths[static_cast<std::size_t>(f)] == morphcl::frame_path(spec, f));
    const Shape back = morphcl::read_shape(paths[static_cast<std::size_t>(f)]);
    REQUIRE(back.dim() == shape.dim());
    REQUIRE(back.n_vertices() == shape.n_vertices());
    REQUIRE(back.F == shape.F);
    REQUIRE(back.E == shape.E);
    for (int i = 0; i < shape.n_vertices(); ++i) {
      for (int c = 0; c < shape.dim(); ++c) {
        const T expected = values[(static_cast<std::size_t>(f) * shape.n_vertices() + i) * shape.dim() + c];
        REQUIRE(static_cast<T>(back.V(i, c)) == expected);
      }
    }
  }
}

inline Shape test_polygon() {
  Shape polygon;
  polygon.V.resize(5, 2);
  polygon.V << 0, 0, 2, 0, 2.5, 1, 1, 2, -0.5, 1;
  polygon.F.resize(0, 3);
  polygon.source = "pentagon.xy";
  return polygon;
}

/// GLB stores frame k as frame 0 plus a float32 difference: reading it back adds two float32 values in double, so a
/// frame comes back within one float32 rounding of |P_k - P_0| (relative to the frames' largest coordinate, 1.2e-7).
constexpr double kGlbTolerance = 2.5e-7;

/// A random mesh: a jittered grid of about n vertices (the rest isolated), random heights; or a random polygon.
inline Shape random_shape(std::mt19937& rng, int n_vertices, int dim) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Shape s;
  s.V.resize(n_vertices, dim);
  for (int i = 0; i < n_vertices; ++i)
    for (int c = 0; c < dim; ++c) s.V(i, c) = 10.0 * u(rng);
  std::vector<int> corners;
  if (dim == 3) {
    const int side = static_cast<int>(std::sqrt(static_cast<double>(n_vertices)));
    for (int r = 0; r + 1 < side; ++r)
      for (int c = 0; c + 1 < side; ++c) {
        const int a = r * side + c, b = a + 1, d = a + side, e = d + 1;
        corners.insert(corners.end(), {a, b, e, a, e, d});
      }
  }
  s.F.resize(static_cast<Eigen::Index>(corners.size() / 3), 3);
  for (std::size_t k = 0; k < corners.size(); ++k)
    s.F(static_cast<Eigen::Index>(k / 3), static_cast<Eigen::Index>(k % 3)) = corners[k];
  s.source = dim == 3 ? "random.obj" : "random.xy";
  return s;
}

/// A random tetrahedral mesh of n_vertices >= 4 vertices: a strip of tetrahedra (i, i+1, i+2, i+3) in random
/// orientations, and as many again of four random different vertices.
inline Shape random_tet_mesh(std::mt19937& rng, int n_vertices) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> pick(0, n_vertices - 1);
  Shape s;
  s.V.resize(n_vertices, 3);
  for (int i = 0; i < n_vertices; ++i)
    for (int c = 0; c < 3; ++c) s.V(i, c) = 10.0 * u(rng);
  std::vector<std::array<int, 4>> tets;
  for (int i = 0; i + 3 < n_vertices; ++i) {
    std::array<int, 4> t{i, i + 1, i + 2, i + 3};
    if (pick(rng) % 2) std::swap(t[0], t[1]);
    tets.push_back(t);
  }
  for (std::size_t k = 0, n = tets.size(); k < n; ++k) {
    std::array<int, 4> t{};
    for (int c = 0; c < 4; ++c) {
      do t[static_cast<std::size_t>(c)] = pick(rng);
      while (std::find(t.begin(), t.begin() + c, t[static_cast<std::size_t>(c)]) != t.begin() + c);
    }
    tets.push_back(t);
  }
  s.T.resize(static_cast<Eigen::Index>(tets.size()), 4);
  for (std::size_t t = 0; t < tets.size(); ++t)
    for (int c = 0; c < 4; ++c) s.T(static_cast<Eigen::Index>(t), c) = tets[t][static_cast<std::size_t>(c)];
  s.F.resize(0, 3);
  s.source = "random.msh";
  return s;
}

/// One tetrahedron and a fifth vertex on the far side of its face (1 2 3): two tetrahedra sharing that face.
inline Shape two_tets(const std::string& source) {
  Shape s;
  s.V.resize(5, 3);
  s.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1;
  s.T.resize(2, 4);
  s.T << 0, 1, 2, 3, 1, 2, 3, 4;
  s.F.resize(0, 3);
  s.source = source;
  return s;
}

template <typename T>
std::vector<T> random_frames(std::mt19937& rng, const Shape& shape, int n_frames) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<T> values;
  for (int f = 0; f < n_frames; ++f)
    for (int i = 0; i < shape.n_vertices(); ++i)
      for (int c = 0; c < shape.dim(); ++c) values.push_back(static_cast<T>(shape.V(i, c) + f * u(rng)));
  return values;
}

template <typename T>
morphcl::FrameBlock block_of(const std::vector<T>& values, const Shape& shape, int first, int count, int offset = 0,
                             const std::vector<T>* normals = nullptr) {
  morphcl::FrameBlock block;
  block.first_frame = first;
  block.n_frames = count;
  block.n_vertices = shape.n_vertices();
  block.dim = shape.dim();
  const std::size_t at = static_cast<std::size_t>(offset) * shape.n_vertices() * shape.dim();
  const std::size_t at_normals = static_cast<std::size_t>(offset) * shape.n_vertices() * 3;
  if constexpr (std::is_same_v<T, float>) {
    block.f32 = values.data() + at;
    if (normals) block.normals_f32 = normals->data() + at_normals;
  } else {
    block.f64 = values.data() + at;
    if (normals) block.normals_f64 = normals->data() + at_normals;
  }
  return block;
}

/// Writes the frames in blocks of `block_size` and returns the paths.
template <typename T>
std::vector<std::string> write_all(const morphcl::OutputSpec& spec, const Shape& shape, const std::vector<T>& values,
                                   int n_frames, int block_size, const std::vector<T>* normals = nullptr) {
  morphcl::FrameWriter writer(spec, shape, n_frames);
  for (int first = 0; first < n_frames; first += block_size)
    writer.write(block_of(values, shape, first, std::min(block_size, n_frames - first), first, normals));
  return writer.finish();
}

/// The value of frame f, vertex i, coordinate c as the format stores it (float32 for every animation format).
template <typename T>
double stored(const std::vector<T>& values, const Shape& shape, int f, int i, int c) {
  if (c >= shape.dim()) return 0.0;
  const T v = values[(static_cast<std::size_t>(f) * shape.n_vertices() + i) * shape.dim() + c];
  return static_cast<double>(static_cast<float>(v));
}

template <typename T>
void check_read_back(const std::string& format, const Shape& shape, int n_frames, std::mt19937& rng) {
  TempDir dir;
  const std::vector<T> values = random_frames<T>(rng, shape, n_frames);
  const std::string path = dir.file("anim." + format);
  const morphcl::OutputSpec spec = morphcl::make_output_spec(path, "", "s", shape, n_frames);
  REQUIRE(morphcl::is_single_file(spec.format));
  REQUIRE(write_all(spec, shape, values, n_frames, 2) == std::vector<std::string>{path});
  REQUIRE(dir.list() == std::vector<std::string>{"anim." + format});
  const morphcl::FrameData back = morphcl::read_frames(path);
  const int dim = format == "npy" ? shape.dim() : 3;
  REQUIRE(back.n_frames == n_frames);
  REQUIRE(back.n_vertices == shape.n_vertices());
  REQUIRE(back.dim == dim);
  REQUIRE(back.positions.size() == static_cast<std::size_t>(n_frames) * shape.n_vertices() * dim);
  REQUIRE(back.times.size() == static_cast<std::size_t>(n_frames));
  double scale = 0.0, worst = 0.0;
  for (const T v : values) scale = std::max(scale, std::abs(static_cast<double>(v)));
  for (int f = 0; f < n_frames; ++f)
    for (int i = 0; i < shape.n_vertices(); ++i)
      for (int c = 0; c < dim; ++c) {
        const double expected =
            format == "npy"
                ? static_cast<double>(values[(static_cast<std::size_t>(f) * shape.n_vertices() + i) * shape.dim() + c])
                : stored(values, shape, f, i, c);
        const double got = back.positions[(static_cast<std::size_t>(f) * shape.n_vertices() + i) * dim + c];
        if (format == "glb") {
          worst = std::max(worst, std::abs(got - expected));
        } else if (got != expected) {
          FAIL_CHECK("frame " << f << " vertex " << i << " coordinate " << c << ": read " << got << ", wrote "
                              << expected);
          return;
        }
      }
  CHECK(worst <= kGlbTolerance * scale);
  for (int f = 0; f < n_frames; ++f) {
    INFO("frame " << f);
    if (format == "pc2") CHECK(back.times[static_cast<std::size_t>(f)] == f + 1);
    // Every format puts frame number f + 1 at time code f + 1, or (f + 1) / fps seconds.
    if (format == "mdd" || format == "glb")
      CHECK(back.times[static_cast<std::size_t>(f)] == Approx((f + 1) / 24.0).margin(1e-7));
    if (format == "usda") CHECK(back.times[static_cast<std::size_t>(f)] == f + 1);
  }
  if (format == "glb" || (format == "usda" && !shape.is_polygon())) CHECK(back.faces == shape.F);
}

/// Writes n_frames random frames of a tetrahedral mesh as a sequence of `format` (vtu, msh) in blocks of 2 and reads
/// each file back with read_shape: the same tetrahedra, and every coordinate equal to what was written (float32
/// values exactly, as %.9g keeps them; double ones as %.17g does).
template <typename T>
void check_tet_round_trip(const std::string& format, const Shape& shape, int n_frames, std::mt19937& rng) {
  TempDir dir;
  const std::vector<T> values = random_frames<T>(rng, shape, n_frames);
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("out"), format, "tet", shape, n_frames);
  REQUIRE_FALSE(morphcl::is_single_file(spec.format));
  const std::vector<std::string> paths = write_all(spec, shape, values, n_frames, 2);
  REQUIRE(paths.size() == static_cast<std::size_t>(n_frames));
  REQUIRE(no_part_files(dir));
  for (int f = 0; f < n_frames; ++f) {
    const std::string& path = paths[static_cast<std::size_t>(f)];
    INFO("frame " << f << " in " << path);
    REQUIRE(path == morphcl::frame_path(spec, f));
    REQUIRE(fs::path(path).extension().string() == "." + format);
    const Shape back = morphcl::read_shape(path);
    REQUIRE(back.is_tet_mesh());
    REQUIRE(back.T == shape.T);
    REQUIRE(back.n_faces() == 0);
    REQUIRE(back.n_segments() == 0);
    REQUIRE(back.V.rows() == shape.V.rows());
    REQUIRE(back.V.cols() == 3);
    for (int i = 0; i < shape.n_vertices(); ++i)
      for (int c = 0; c < 3; ++c) {
        const T expected = values[(static_cast<std::size_t>(f) * shape.n_vertices() + i) * 3 + c];
        if (static_cast<T>(back.V(i, c)) != expected) {
          FAIL("vertex " << i << " coordinate " << c << ": read " << back.V(i, c) << ", wrote " << expected);
        }
      }
  }
}

}  // namespace morphcl_io_test

using namespace morphcl_io_test;  // NOLINT: the tests' own vocabulary
