// The animation formats (PC2, MDD, GLB, USDA) and NPY read back, byte layouts, independent readers (numpy,
// tinygltf), frame selection and global frame numbers, normals in OBJ/PLY/GLB, and malformed files.
#include <catch2/catch.hpp>

// The library holds tinygltf's implementation, built with these options: the declarations must match them.
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "morphcl/io/io.hpp"
#include "test_tempdir.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using morphcl::Error;
using morphcl::Exit;
using morphcl::FrameFormat;
using morphcl::Shape;
using morphcl_test::require_error;
using morphcl_test::skip;
using morphcl_test::test_seed;

namespace {

/// GLB stores frame k as frame 0 plus a float32 difference: reading it back adds two float32 values in double, so a
/// frame comes back within one float32 rounding of |P_k - P_0| (relative to the frames' largest coordinate, 1.2e-7).
constexpr double kGlbTolerance = 2.5e-7;

// A directory of its own per test, named after this file.
struct TempDir : morphcl_test::TempDir {
  TempDir() : morphcl_test::TempDir("anim") {}
};

using morphcl_test::read_bytes;

/// A random mesh: a jittered grid of about n vertices (the rest isolated), random heights; or a random polygon.
Shape random_shape(std::mt19937& rng, int n_vertices, int dim) {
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
    if (format == "mdd" || format == "glb")
      CHECK(back.times[static_cast<std::size_t>(f)] == Approx(f / 24.0).margin(1e-7));
    if (format == "usda") CHECK(back.times[static_cast<std::size_t>(f)] == f + 1);
  }
  if (format == "glb" || (format == "usda" && !shape.is_polygon())) CHECK(back.faces == shape.F);
}

}  // namespace

TEST_CASE("anim: every single-file format reads back the frames written, in float and double", "[io]") {
  const unsigned seed = test_seed(101);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const int n_vertices : {1, 7, 93}) {
    for (const int n_frames : {1, 3, 17}) {
      const Shape mesh = random_shape(rng, n_vertices, 3);
      const Shape polygon = random_shape(rng, std::max(3, n_vertices), 2);
      for (const char* format : {"pc2", "mdd", "glb", "usda", "npy"}) {
        INFO("format " << format << ", " << n_vertices << " vertices, " << n_frames << " frames");
        check_read_back<float>(format, mesh, n_frames, rng);
        check_read_back<double>(format, mesh, n_frames, rng);
        if (std::string(format) != "glb") {
          check_read_back<float>(format, polygon, n_frames, rng);
          check_read_back<double>(format, polygon, n_frames, rng);
        }
      }
    }
  }
}

TEST_CASE("anim: the formats follow the extension and --format, and GLB refuses polygons", "[io]") {
  TempDir dir;
  const unsigned seed = test_seed(102);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape mesh = random_shape(rng, 9, 3);
  const Shape polygon = random_shape(rng, 5, 2);
  for (const char* ext : {"pc2", "mdd", "glb", "usda"}) {
    INFO(ext);
    const morphcl::OutputSpec by_name = morphcl::make_output_spec(dir.file(std::string("a.") + ext), "", "s", mesh, 3);
    CHECK(morphcl::extension_of(by_name.format) == std::string(ext));
    CHECK(morphcl::frame_path(by_name, 2) == dir.file(std::string("a.") + ext));
    const morphcl::OutputSpec in_dir = morphcl::make_output_spec(dir.file("d"), ext, "s", mesh, 3);
    CHECK(morphcl::frame_path(in_dir, 0) == (fs::path(dir.file("d")) / (std::string("s.") + ext)).string());
    CHECK(morphcl::parse_frame_format(ext) == by_name.format);
    require_error([&] { morphcl::make_output_spec(dir.file("f.%04d.") + ext, "", "s", mesh, 3); }, Exit::usage,
                  {"single file"});
  }
  require_error([&] { morphcl::make_output_spec(dir.file("p.glb"), "", "s", polygon, 3); }, Exit::usage,
                {"random.xy", "polygon", "glb"});
  require_error([&] { morphcl::make_output_spec(dir.file("p.pc2"), "glb", "s", mesh, 3); }, Exit::usage,
                {"pc2", "glb"});
  CHECK(morphcl::make_output_spec(dir.file("p.PC2"), "", "s", polygon, 3).format == FrameFormat::pc2);
}

TEST_CASE("pc2: the header is Blender's and frame k starts at byte 32 + 12 V k", "[io]") {
  TempDir dir;
  const unsigned seed = test_seed(103);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const int n_vertices : {1, 7, 93}) {
    const Shape mesh = random_shape(rng, n_vertices, 3);
    constexpr int n_frames = 17;
    const std::vector<double> values = random_frames<double>(rng, mesh, n_frames);
    const std::string path = dir.file("p.pc2");
    write_all(morphcl::make_output_spec(path, "", "s", mesh, n_frames), mesh, values, n_frames, 5);
    const std::string bytes = read_bytes(path);
    REQUIRE(bytes.size() == 32 + static_cast<std::size_t>(12) * n_vertices * n_frames);
    CHECK(bytes.compare(0, 12, std::string("POINTCACHE2\0", 12)) == 0);
    std::int32_t version = 0, points = 0, samples = 0;
    float start = 0, rate = 0;
    std::memcpy(&version, bytes.data() + 12, 4);
    std::memcpy(&points, bytes.data() + 16, 4);
    std::memcpy(&start, bytes.data() + 20, 4);
    std::memcpy(&rate, bytes.data() + 24, 4);
    std::memcpy(&samples, bytes.data() + 28, 4);
    CHECK(version == 1);
    CHECK(points == n_vertices);
    CHECK(start == 1.0f);
    CHECK(rate == 1.0f);
    CHECK(samples == n_frames);
    for (const int k : {0, 1, 8, 16}) {
      for (int i = 0; i < n_vertices; ++i)
        for (int c = 0; c < 3; ++c) {
          float v = 0;
          std::memcpy(&v, bytes.data() + 32 + 12 * (static_cast<std::size_t>(n_vertices) * k + i) + 4 * c, 4);
          REQUIRE(v == static_cast<float>(stored(values, mesh, k, i, c)));
        }
    }
  }
}

namespace {

std::string python_with_numpy() {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("MORPHCL_PYTHON")) candidates.emplace_back(env);
  candidates.emplace_back("python3");
  for (const std::string& python : candidates)
    if (std::system((python + " -c \"import numpy\" > /dev/null 2>&1").c_str()) == 0) return python;
  return "";
}

/// Runs `script` (with the data file and a result file as arguments) and returns the numbers it printed.
std::vector<double> numpy_numbers(const TempDir& dir, const std::string& python, const std::string& script,
                                  const std::string& data) {
  const std::string code = dir.write("read.py", script);
  const std::string result = dir.file("result.txt");
  REQUIRE(std::system((python + " " + code + " " + data + " " + result).c_str()) == 0);
  std::istringstream in(read_bytes(result));
  std::vector<double> numbers;
  double x = 0;
  while (in >> x) numbers.push_back(x);
  return numbers;
}

}  // namespace

TEST_CASE("pc2, mdd and npy: numpy reads the layouts independently", "[io]") {
  const std::string python = python_with_numpy();
  if (python.empty()) {
    skip("python3 with numpy not found (set MORPHCL_PYTHON to one): PC2/MDD/NPY are not checked with numpy");
    return;
  }
  TempDir dir;
  const unsigned seed = test_seed(104);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape mesh = random_shape(rng, 93, 3);
  constexpr int n_frames = 3;
  const std::vector<float> values = random_frames<float>(rng, mesh, n_frames);
  std::vector<double> expected;
  for (const float v : values) expected.push_back(static_cast<double>(v));
  const std::string pc2 = dir.file("a.pc2"), mdd = dir.file("a.mdd"), npy = dir.file("a.npy");
  for (const std::string& path : {pc2, mdd, npy})
    write_all(morphcl::make_output_spec(path, "", "s", mesh, n_frames), mesh, values, n_frames, 2);
  const std::string print = "    for x in a.ravel(): out.write(repr(float(x)) + '\\n')\n";
  const std::vector<double> from_pc2 =
      numpy_numbers(dir, python,
                    "import sys, numpy\n"
                    "h = numpy.fromfile(sys.argv[1], dtype='<i4', count=8)\n"
                    "assert open(sys.argv[1], 'rb').read(12) == b'POINTCACHE2\\0'\n"
                    "points, samples = int(h[4]), int(h[7])\n"
                    "a = numpy.fromfile(sys.argv[1], dtype='<f4', offset=32).reshape(samples, points, 3)\n"
                    "with open(sys.argv[2], 'w') as out:\n" +
                        print,
                    pc2);
  CHECK(from_pc2 == expected);
  const std::vector<double> from_mdd =
      numpy_numbers(dir, python,
                    "import sys, numpy\n"
                    "frames, points = (int(x) for x in numpy.fromfile(sys.argv[1], dtype='>i4', count=2))\n"
                    "times = numpy.fromfile(sys.argv[1], dtype='>f4', count=frames, offset=8)\n"
                    "assert abs(times[-1] - (frames - 1) / 24.0) < 1e-6\n"
                    "a = numpy.fromfile(sys.argv[1], dtype='>f4', offset=8 + 4 * frames).reshape(frames, points, 3)\n"
                    "with open(sys.argv[2], 'w') as out:\n" +
                        print,
                    mdd);
  CHECK(from_mdd == expected);
  const std::vector<double> from_npy =
      numpy_numbers(dir, python,
                    "import sys, numpy\na = numpy.load(sys.argv[1])\nassert a.shape == (3, 93, 3)\n"
                    "with open(sys.argv[2], 'w') as out:\n" +
                        print,
                    npy);
  CHECK(from_npy == expected);
}

namespace {

/// The float values of accessor `index` of a tinygltf model, as the glTF spec lays them out.
std::vector<float> accessor_floats(const tinygltf::Model& model, int index) {
  const tinygltf::Accessor& a = model.accessors.at(static_cast<std::size_t>(index));
  REQUIRE(a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT);
  const tinygltf::BufferView& view = model.bufferViews.at(static_cast<std::size_t>(a.bufferView));
  const int components = a.type == TINYGLTF_TYPE_VEC3 ? 3 : 1;
  const std::size_t stride = view.byteStride ? view.byteStride : 4u * components;
  const auto& data = model.buffers.at(static_cast<std::size_t>(view.buffer)).data;
  std::vector<float> values;
  for (std::size_t k = 0; k < a.count; ++k)
    for (int c = 0; c < components; ++c) {
      float v;
      const std::size_t at = view.byteOffset + a.byteOffset + k * stride + 4u * c;
      REQUIRE(at + 4 <= data.size());
      std::memcpy(&v, data.data() + at, 4);
      values.push_back(v);
    }
  return values;
}

/// POSITION accessors need min and max, and they must be the bounds of the data.
void check_bounds(const tinygltf::Model& model, int index) {
  INFO("accessor " << index);
  const tinygltf::Accessor& a = model.accessors.at(static_cast<std::size_t>(index));
  REQUIRE(a.minValues.size() == 3);
  REQUIRE(a.maxValues.size() == 3);
  const std::vector<float> values = accessor_floats(model, index);
  for (int c = 0; c < 3; ++c) {
    float lo = values[static_cast<std::size_t>(c)], hi = lo;
    for (std::size_t k = static_cast<std::size_t>(c); k < values.size(); k += 3) {
      lo = std::min(lo, values[k]);
      hi = std::max(hi, values[k]);
    }
    CHECK(a.minValues[static_cast<std::size_t>(c)] == static_cast<double>(lo));
    CHECK(a.maxValues[static_cast<std::size_t>(c)] == static_cast<double>(hi));
  }
}

}  // namespace

TEST_CASE("glb: tinygltf reads a mesh, morph targets with min/max, and a one-hot LINEAR weight animation", "[io]") {
  TempDir dir;
  const unsigned seed = test_seed(105);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape mesh = random_shape(rng, 93, 3);
  constexpr int n_frames = 17;
  const std::vector<float> values = random_frames<float>(rng, mesh, n_frames);
  std::vector<float> normals;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::size_t k = 0; k < values.size(); k += 3) {
    double n[3] = {u(rng), u(rng), u(rng) + 2.0};
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (const double c : n) normals.push_back(static_cast<float>(c / len));
  }
  const std::string path = dir.file("a.glb");
  morphcl::OutputSpec spec = morphcl::make_output_spec(path, "", "s", mesh, n_frames);
  spec.normals = true;
  spec.fps = 30.0;
  write_all(spec, mesh, values, n_frames, 4, &normals);

  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  REQUIRE(loader.LoadBinaryFromFile(&model, &err, &warn, path));
  INFO(err << warn);
  REQUIRE(model.meshes.size() == 1);
  REQUIRE(model.meshes[0].primitives.size() == 1);
  const tinygltf::Primitive& p = model.meshes[0].primitives[0];
  CHECK(p.mode == TINYGLTF_MODE_TRIANGLES);
  REQUIRE(p.attributes.count("POSITION") == 1);
  REQUIRE(p.attributes.count("NORMAL") == 1);
  check_bounds(model, p.attributes.at("POSITION"));
  REQUIRE(p.targets.size() == static_cast<std::size_t>(n_frames));
  for (const auto& target : p.targets) {
    REQUIRE(target.count("POSITION") == 1);
    REQUIRE(target.count("NORMAL") == 1);
    check_bounds(model, target.at("POSITION"));
  }
  // The indices are the faces.
  const tinygltf::Accessor& indices = model.accessors.at(static_cast<std::size_t>(p.indices));
  REQUIRE(indices.count == static_cast<std::size_t>(mesh.n_faces()) * 3);
  // The animation: keyframe k at k / fps turns target k fully on.
  REQUIRE(model.animations.size() == 1);
  const tinygltf::Animation& animation = model.animations[0];
  REQUIRE(animation.channels.size() == 1);
  CHECK(animation.channels[0].target_path == "weights");
  CHECK(animation.channels[0].target_node == 0);
  const tinygltf::AnimationSampler& sampler =
      animation.samplers.at(static_cast<std::size_t>(animation.channels[0].sampler));
  CHECK(sampler.interpolation == "LINEAR");
  const std::vector<float> times = accessor_floats(model, sampler.input);
  REQUIRE(times.size() == static_cast<std::size_t>(n_frames));
  const tinygltf::Accessor& input = model.accessors.at(static_cast<std::size_t>(sampler.input));
  REQUIRE(input.minValues.size() == 1);
  CHECK(input.minValues[0] == 0.0);
  CHECK(input.maxValues[0] == Approx((n_frames - 1) / 30.0));
  for (int k = 0; k < n_frames; ++k) CHECK(times[static_cast<std::size_t>(k)] == Approx(k / 30.0));
  const std::vector<float> weights = accessor_floats(model, sampler.output);
  REQUIRE(weights.size() == static_cast<std::size_t>(n_frames) * n_frames);
  for (int k = 0; k < n_frames; ++k)
    for (int j = 0; j < n_frames; ++j)
      CHECK(weights[static_cast<std::size_t>(k * n_frames + j)] == (j == k ? 1.0f : 0.0f));

  // Our reader gives back the positions and normals.
  const morphcl::FrameData back = morphcl::read_glb(path);
  REQUIRE(back.normals.size() == normals.size());
  double worst = 0;
  for (std::size_t k = 0; k < normals.size(); ++k)
    worst = std::max(worst, std::abs(back.normals[k] - static_cast<double>(normals[k])));
  CHECK(worst <= kGlbTolerance * 2.0);
}

TEST_CASE("frames: the selection grammar, and errors that name the item", "[io]") {
  using morphcl::parse_frame_selection;
  CHECK(parse_frame_selection("", 4) == std::vector<int>{0, 1, 2, 3});
  CHECK(parse_frame_selection("3", 4) == std::vector<int>{2});
  CHECK(parse_frame_selection("1-3", 10) == std::vector<int>{0, 1, 2});
  CHECK(parse_frame_selection("1-10:3", 10) == std::vector<int>{0, 3, 6, 9});
  CHECK(parse_frame_selection("2-9:4, 1 ,5-6", 10) == std::vector<int>{0, 1, 4, 5});
  CHECK(parse_frame_selection("7,1-3,2", 10) == std::vector<int>{0, 1, 2, 6});
  CHECK(parse_frame_selection("1-100,120-200:2", 200).size() == 141);
  CHECK(parse_frame_selection("5-5:1000", 10) == std::vector<int>{4});
  const std::vector<std::pair<std::string, std::string>> bad = {{"0", "outside the frames 1-10"},
                                                                {"11", "outside the frames 1-10"},
                                                                {"5-3", "ends before it starts"},
                                                                {"1-11", "outside"},
                                                                {"x", "whole number"},
                                                                {"1-", "whole number"},
                                                                {"-3", "whole number"},
                                                                {"1-5:0", "step"},
                                                                {"1-5:", "step"},
                                                                {"3:2", "a step needs a range"},
                                                                {"2.5", "whole number"},
                                                                {"1-2-3", "whole number"}};
  for (const auto& [item, why] : bad) {
    INFO(item);
    require_error([&] { parse_frame_selection("1," + item, 10); }, Exit::usage, {"'" + item + "'", why});
  }
  require_error([&] { parse_frame_selection("1,,2", 10); }, Exit::usage, {"empty item"});
  require_error([&] { parse_frame_selection("1,", 10); }, Exit::usage, {"empty item"});
}

TEST_CASE("frames: sequence files are named by their global frame, single files record it", "[io]") {
  TempDir dir;
  const unsigned seed = test_seed(106);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape mesh = random_shape(rng, 7, 3);
  const std::vector<int> selection = {2, 5, 9};
  const std::vector<double> values = random_frames<double>(rng, mesh, 3);
  morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("seq"), "obj", "frame", mesh, 10);
  spec.frames = selection;
  const auto paths = write_all(spec, mesh, values, 3, 2);
  const fs::path seq = dir.file("seq");
  CHECK(paths == std::vector<std::string>{(seq / "frame.0003.obj").string(), (seq / "frame.0006.obj").string(),
                                          (seq / "frame.0010.obj").string()});
  // Frame 2 of the selection is global frame 9: the file holds the third block of values.
  const Shape third = morphcl::read_shape(paths[2]);
  CHECK(third.V(0, 0) == values[2 * 7 * 3]);

  // A complete file is never rewritten: frames_not_written skips it.
  CHECK(morphcl::frames_not_written(spec, {0, 2, 3, 5, 9}) == std::vector<int>{0, 3});

  morphcl::OutputSpec pc2 = morphcl::make_output_spec(dir.file("a.pc2"), "", "s", mesh, 10);
  pc2.frames = {2, 4, 6};
  write_all(pc2, mesh, values, 3, 3);
  const morphcl::FrameData back = morphcl::read_pc2(dir.file("a.pc2"));
  CHECK(back.times == std::vector<double>{3, 5, 7});  // start = frame number 3, sample rate 2
  CHECK(morphcl::frames_not_written(pc2, {1, 2}).empty());

  morphcl::OutputSpec mdd = morphcl::make_output_spec(dir.file("a.mdd"), "", "s", mesh, 10);
  mdd.frames = selection;
  mdd.fps = 10.0;
  write_all(mdd, mesh, values, 3, 1);
  const morphcl::FrameData times = morphcl::read_mdd(dir.file("a.mdd"));
  REQUIRE(times.times.size() == 3);
  CHECK(times.times[1] == Approx(0.5));
  CHECK(times.times[2] == Approx(0.9));

  morphcl::OutputSpec usda = morphcl::make_output_spec(dir.file("a.usda"), "", "s", mesh, 10);
  usda.frames = selection;
  write_all(usda, mesh, values, 3, 2);
  const std::string text = read_bytes(dir.file("a.usda"));
  CHECK(text.find("startTimeCode = 3\n") != std::string::npos);
  CHECK(text.find("endTimeCode = 10\n") != std::string::npos);
  CHECK(morphcl::read_usda(dir.file("a.usda")).times == std::vector<double>{3, 6, 10});

  morphcl::OutputSpec wrong = spec;
  wrong.frames = {3, 2, 5};
  require_error([&] { morphcl::FrameWriter(wrong, mesh, 3); }, Exit::software, {"increase"});
  wrong.frames = {1, 2};
  require_error([&] { morphcl::FrameWriter(wrong, mesh, 3); }, Exit::software, {"2 frames"});
}

TEST_CASE("normals: OBJ writes vn and f a//a, PLY nx ny nz, and formats without normals refuse them", "[io]") {
  TempDir dir;
  const unsigned seed = test_seed(107);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape mesh = random_shape(rng, 16, 3);
  const std::vector<float> values = random_frames<float>(rng, mesh, 2);
  std::vector<float> normals;
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (std::size_t k = 0; k < values.size(); ++k) normals.push_back(u(rng));
  for (const char* format : {"obj", "ply"}) {
    INFO(format);
    morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file(format), format, "f", mesh, 2);
    spec.normals = true;
    const auto paths = write_all(spec, mesh, values, 2, 1, &normals);
    REQUIRE(paths.size() == 2);
    for (int f = 0; f < 2; ++f) {
      const Shape back = morphcl::read_shape(paths[static_cast<std::size_t>(f)]);
      REQUIRE(back.F == mesh.F);
      for (int i = 0; i < mesh.n_vertices(); ++i)
        for (int c = 0; c < 3; ++c) REQUIRE(static_cast<float>(back.V(i, c)) == values[(f * 16 + i) * 3 + c]);
      const std::string bytes = read_bytes(paths[static_cast<std::size_t>(f)]);
      std::vector<float> written;
      if (std::string(format) == "obj") {
        std::istringstream lines(bytes);
        std::string line;
        int faces = 0;
        while (std::getline(lines, line)) {
          if (line.rfind("vn ", 0) == 0) {
            std::istringstream in(line.substr(3));
            float x = 0;
            while (in >> x) written.push_back(x);
          }
          if (line.rfind("f ", 0) == 0) {
            ++faces;
            std::istringstream in(line.substr(2));
            std::string corner;
            while (in >> corner) {
              const std::size_t slashes = corner.find("//");
              REQUIRE(slashes != std::string::npos);
              CHECK(corner.substr(0, slashes) == corner.substr(slashes + 2));
            }
          }
        }
        CHECK(faces == mesh.n_faces());
      } else {
        REQUIRE(bytes.find("property float nx\nproperty float ny\nproperty float nz\n") != std::string::npos);
        const std::size_t data = bytes.find("end_header\n") + 11;
        for (int i = 0; i < mesh.n_vertices(); ++i)
          for (int c = 0; c < 3; ++c) {
            float v;
            std::memcpy(&v, bytes.data() + data + 24 * static_cast<std::size_t>(i) + 12 + 4 * c, 4);
            written.push_back(v);
          }
      }
      REQUIRE(written.size() == 16 * 3);
      for (std::size_t k = 0; k < written.size(); ++k) REQUIRE(written[k] == normals[f * 48 + k]);
    }
  }
  for (const char* format : {"off", "npy", "pc2", "mdd", "usda"}) {
    morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file(std::string("n.") + format), "", "f", mesh, 2);
    spec.normals = true;
    require_error([&] { morphcl::FrameWriter(spec, mesh, 2); }, Exit::usage, {format, "no normals"});
  }
  morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("m.obj"), "", "f", mesh, 2);
  spec.normals = true;
  morphcl::FrameWriter writer(spec, mesh, 2);
  require_error([&] { writer.write(block_of(values, mesh, 0, 1)); }, Exit::software, {"normals"});
}

TEST_CASE("anim readers: truncated and malformed files name the byte or line and what was expected", "[io]") {
  TempDir dir;
  const unsigned seed = test_seed(108);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape mesh = random_shape(rng, 4, 3);
  const std::vector<float> values = random_frames<float>(rng, mesh, 3);
  for (const char* format : {"pc2", "mdd", "npy"}) {
    INFO(format);
    const std::string path = dir.file(std::string("whole.") + format);
    write_all(morphcl::make_output_spec(path, "", "s", mesh, 3), mesh, values, 3, 3);
    const std::string bytes = read_bytes(path);
    // Every strict prefix is an error that names a byte.
    for (std::size_t n = 0; n < bytes.size(); ++n) {
      const std::string cut = dir.write(std::string("cut.") + format, bytes.substr(0, n));
      INFO("cut to " << n << " bytes");
      require_error([&] { morphcl::read_frames(cut); }, Exit::data, {cut, "byte", "expected"});
    }
    const std::string longer = dir.write(std::string("long.") + format, bytes + "xxxx");
    require_error([&] { morphcl::read_frames(longer); }, Exit::data, {longer, "byte"});
  }
  {
    std::string bytes = read_bytes(dir.file("whole.pc2"));
    bytes[12] = 2;
    require_error([&] { morphcl::read_pc2(dir.write("v.pc2", bytes)); }, Exit::data, {"byte 12", "version 2"});
    bytes = read_bytes(dir.file("whole.pc2"));
    bytes[3] = 'X';
    require_error([&] { morphcl::read_pc2(dir.write("s.pc2", bytes)); }, Exit::data, {"byte 0", "POINTCACHE2"});
    bytes = read_bytes(dir.file("whole.pc2"));
    const float nan = std::nanf("");
    std::memcpy(&bytes[32 + 12 + 4], &nan, 4);
    require_error([&] { morphcl::read_pc2(dir.write("n.pc2", bytes)); }, Exit::data, {"byte 48", "not a finite"});
    bytes = read_bytes(dir.file("whole.pc2"));
    const std::int32_t negative = -1;
    std::memcpy(&bytes[16], &negative, 4);
    require_error([&] { morphcl::read_pc2(dir.write("c.pc2", bytes)); }, Exit::data, {"byte 16", "point count"});
  }
  const std::string usda = dir.file("whole.usda");
  write_all(morphcl::make_output_spec(usda, "", "s", mesh, 3), mesh, values, 3, 3);
  const std::string text = read_bytes(usda);
  const auto mutate = [&](const std::string& from, const std::string& to) {
    std::string changed = text;
    const std::size_t at = changed.find(from);
    REQUIRE(at != std::string::npos);
    changed.replace(at, from.size(), to);
    return dir.write("bad.usda", changed);
  };
  const auto line_of = [&](const std::string& what) {
    return ":" + std::to_string(1 + std::count(text.begin(), text.begin() + static_cast<long>(text.find(what)), '\n')) +
           ":";
  };
  require_error([&] { morphcl::read_usda(mutate("#usda 1.0", "#usda 2.0")); }, Exit::data, {":1:", "#usda 1.0"});
  require_error([&] { morphcl::read_usda(mutate("timeSamples = {", "timeSamples = [")); }, Exit::data,
                {line_of("timeSamples = {"), "expected '{'"});
  require_error([&] { morphcl::read_usda(mutate("), (", "), ")); }, Exit::data, {line_of("), ("), "expected '('"});
  require_error([&] { morphcl::read_usda(mutate("2: [(", "2: [(1, 2, 3), (")); }, Exit::data,
                {line_of("2: [("), "5 points, expected 4"});
  require_error([&] { morphcl::read_usda(mutate("faceVertexCounts = [3", "faceVertexCounts = [4")); }, Exit::data,
                {"adds up to"});
  require_error([&] { morphcl::read_usda(mutate("2: [(", "2: [(x")); }, Exit::data, {line_of("2: [("), "'x"});
  require_error([&] { morphcl::read_usda(dir.write("cut.usda", text.substr(0, text.size() / 2))); }, Exit::data,
                {"cut.usda:", "expected"});
  require_error([&] { morphcl::read_usda(dir.file("missing.usda")); }, Exit::no_input, {"missing.usda"});

  const std::string glb = dir.file("whole.glb");
  write_all(morphcl::make_output_spec(glb, "", "s", mesh, 3), mesh, values, 3, 3);
  const std::string glb_bytes = read_bytes(glb);
  for (const std::size_t n :
       {std::size_t{0}, std::size_t{11}, std::size_t{20}, glb_bytes.size() / 2, glb_bytes.size() - 4}) {
    INFO("GLB cut to " << n);
    require_error([&] { morphcl::read_glb(dir.write("cut.glb", glb_bytes.substr(0, n))); }, Exit::data, {"cut.glb"});
  }
  require_error([&] { morphcl::read_frames(dir.write("x.stl", "solid")); }, Exit::usage, {"x.stl", ".pc2"});
}

namespace {

/// A PC2 header with the given counts, followed by `frame_bytes` bytes of float zeros.
std::string pc2_bytes(std::int32_t points, std::int32_t samples, std::size_t frame_bytes) {
  std::string bytes("POINTCACHE2\0", 12);
  const auto word = [&](auto value) {
    char raw[4];
    std::memcpy(raw, &value, 4);
    bytes.append(raw, 4);
  };
  word(std::int32_t{1});
  word(points);
  word(1.0f);
  word(24.0f);
  word(samples);
  return bytes + std::string(frame_bytes, '\0');
}

/// An NPY file of '<f4' with the shape written as given and `data_bytes` bytes of zeros.
std::string npy_bytes(const std::string& shape, std::size_t data_bytes) {
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + shape + "), }";
  header.append((64 - (10 + header.size() + 1) % 64) % 64, ' ');
  header += '\n';
  std::string bytes = "\x93NUMPY\x01";
  bytes += '\0';
  bytes += static_cast<char>(header.size() & 0xff);
  bytes += static_cast<char>(header.size() >> 8);
  return bytes + header + std::string(data_bytes, '\0');
}

/// The GLB with its JSON chunk changed by `edit` (the lengths rewritten to match).
template <class Edit>
std::string edited_glb(const std::string& glb, Edit&& edit) {
  std::uint32_t json_length = 0;
  std::memcpy(&json_length, glb.data() + 12, 4);
  nlohmann::json json = nlohmann::json::parse(glb.substr(20, json_length));
  edit(json);
  std::string text = json.dump();
  text.append((4 - text.size() % 4) % 4, ' ');
  const std::string rest = glb.substr(20 + json_length);
  const auto word = [](std::uint32_t value) {
    char raw[4];
    std::memcpy(raw, &value, 4);
    return std::string(raw, 4);
  };
  return "glTF" + word(2) + word(static_cast<std::uint32_t>(20 + text.size() + rest.size())) +
         word(static_cast<std::uint32_t>(text.size())) + "JSON" + text + rest;
}

}  // namespace

TEST_CASE("pc2: counts whose bytes pass 2^64, and samples of no points, are errors without the memory", "[io]") {
  TempDir dir;
  // 718524582 samples of 2139423913 points are 2^64 + 776 bytes: a product that wraps would expect 776.
  require_error([&] { morphcl::read_pc2(dir.write("wrap.pc2", pc2_bytes(2139423913, 718524582, 776))); }, Exit::data,
                {"wrap.pc2", "byte 32", "expected frame 0 of 718524582"});
  // A 32-byte file of a billion samples of no points would need 8 GB of times.
  require_error([&] { morphcl::read_pc2(dir.write("empty.pc2", pc2_bytes(0, 1000000000, 0))); }, Exit::data,
                {"empty.pc2", "byte 28", "1000000000 samples of 0 points"});
  const morphcl::FrameData none = morphcl::read_pc2(dir.write("none.pc2", pc2_bytes(0, 0, 0)));
  CHECK(none.n_frames == 0);
  const morphcl::FrameData one = morphcl::read_pc2(dir.write("one.pc2", pc2_bytes(1, 2, 24)));
  CHECK(one.n_frames == 2);
  CHECK(one.positions == std::vector<double>(6, 0.0));
}

TEST_CASE("npy: a shape whose count passes 2^63, and frames of no vertices, are errors", "[io]") {
  TempDir dir;
  // (2^31 - 1)^2 x 3 overflows a signed 64-bit product.
  require_error([&] { morphcl::read_npy(dir.write("wrap.npy", npy_bytes("2147483647, 2147483647, 3", 12))); },
                Exit::data, {"wrap.npy", "13835058042397261827 values of 4 bytes", "found 12 bytes"});
  require_error([&] { morphcl::read_npy(dir.write("empty.npy", npy_bytes("2147483647, 0, 3", 0))); }, Exit::data,
                {"empty.npy", "2147483647 frames of 0 vertices"});
  require_error([&] { morphcl::read_npy(dir.write("odd.npy", npy_bytes("1, 1, 3", 13))); }, Exit::data,
                {"odd.npy", "3 values of 4 bytes", "found 13 bytes"});
  const morphcl::FrameData none = morphcl::read_npy(dir.write("none.npy", npy_bytes("0, 0, 3", 0)));
  CHECK(none.n_frames == 0);
  const morphcl::FrameData one = morphcl::read_npy(dir.write("one.npy", npy_bytes("1, 2, 2", 16)));
  CHECK((one.n_frames == 1 && one.n_vertices == 2 && one.dim == 2 && one.positions.size() == 4));
}

TEST_CASE("usda: a coordinate beyond float and face counts whose sum overflows are errors", "[io]") {
  TempDir dir;
  const auto usda = [](const std::string& counts, const std::string& point) {
    return "#usda 1.0\n(\n    timeCodesPerSecond = 24\n)\ndef Mesh \"m\"\n{\n    int[] faceVertexCounts = [" + counts +
           "]\n    int[] faceVertexIndices = [0, 1, 2]\n    point3f[] points.timeSamples = {\n        1: [(0, 0, 0), "
           "(1, 0, 0), " +
           point + "],\n    }\n}\n";
  };
  const morphcl::FrameData good = morphcl::read_usda(dir.write("good.usda", usda("3", "(0, 1, 3.4028234e38)")));
  CHECK(good.positions.back() == static_cast<double>(std::numeric_limits<float>::max()));
  require_error([&] { morphcl::read_usda(dir.write("big.usda", usda("3", "(0, 1, 3.5e38)"))); }, Exit::data,
                {"big.usda:10:", "coordinate z of point 2", "float range"});
  require_error([&] { morphcl::read_usda(dir.write("small.usda", usda("3", "(-1e39, 1, 0)"))); }, Exit::data,
                {"small.usda:10:", "coordinate x of point 2", "float range"});
  require_error(
      [&] { morphcl::read_usda(dir.write("sum.usda", usda("9223372036854775807, 9223372036854775807", "(0, 1, 0)"))); },
      Exit::data, {"sum.usda", "adds up to more than the 3 corners"});
}

namespace {
// A GLB of 3 frames of a random 4-vertex mesh, written to DIR/whole.glb: what the GLB reader tests edit.
struct SmallGlb {
  Shape mesh;
  std::vector<float> values;
  std::string bytes;
};
SmallGlb small_glb(TempDir& dir, std::mt19937& rng) {
  SmallGlb g;
  g.mesh = random_shape(rng, 4, 3);
  g.values = random_frames<float>(rng, g.mesh, 3);
  const std::string whole = dir.file("whole.glb");
  write_all(morphcl::make_output_spec(whole, "", "s", g.mesh, 3), g.mesh, g.values, 3, 3);
  g.bytes = read_bytes(whole);
  return g;
}
}  // namespace

TEST_CASE("glb: sizes near 2^64, missing buffers or normals, times that miss the targets and folders are errors",
          "[io]") {
  TempDir dir;
  const unsigned seed = test_seed(109);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const SmallGlb small = small_glb(dir, rng);
  const Shape& mesh = small.mesh;
  const std::vector<float>& values = small.values;
  const std::string& glb = small.bytes;
  REQUIRE(morphcl::read_glb(dir.write("same.glb", edited_glb(glb, [](nlohmann::json&) {}))).n_frames == 3);
  const auto accessor_of = [](const nlohmann::json& json, const std::string& attribute) {
    return json["meshes"][0]["primitives"][0]["attributes"][attribute].get<int>();
  };
  const auto indices_of = [](const nlohmann::json& json) {
    return json["meshes"][0]["primitives"][0]["indices"].get<int>();
  };
  // (count - 1) x 12 + 12 wraps to 20 bytes.
  const std::string count_wrap = dir.write("count.glb", edited_glb(glb, [&](nlohmann::json& json) {
    json["accessors"][accessor_of(json, "POSITION")]["count"] = std::uint64_t{1537228672809129303u};
  }));
  require_error([&] { morphcl::read_glb(count_wrap); }, Exit::data, {"count.glb", "POSITION", "do not fit"});
  const std::string offset_wrap = dir.write("offset.glb", edited_glb(glb, [&](nlohmann::json& json) {
    json["accessors"][accessor_of(json, "POSITION")]["byteOffset"] = std::uint64_t{18446744073709551600u};
  }));
  require_error([&] { morphcl::read_glb(offset_wrap); }, Exit::data, {"offset.glb"});
  // count x 4 wraps to 8 bytes.
  const std::string index_wrap = dir.write("index.glb", edited_glb(glb, [&](nlohmann::json& json) {
    json["accessors"][indices_of(json)]["count"] = std::uint64_t{4611686018427387906u};
  }));
  require_error([&] { morphcl::read_glb(index_wrap); }, Exit::data, {"index.glb", "indices run past the buffer"});
  const std::string no_buffer = dir.write("buffer.glb", edited_glb(glb, [&](nlohmann::json& json) {
    json["bufferViews"][json["accessors"][indices_of(json)]["bufferView"].get<int>()]["buffer"] = 5;
  }));
  require_error([&] { morphcl::read_glb(no_buffer); }, Exit::data, {"buffer.glb", "has no buffer"});
  const std::string times = dir.write("times.glb", edited_glb(glb, [&](nlohmann::json& json) {
    json["meshes"][0]["primitives"][0]["targets"].erase(2);
  }));
  require_error([&] { morphcl::read_glb(times); }, Exit::data, {"times.glb", "3 keyframe times for 2 morph targets"});
  // Fewer normals than positions: the targets' normals were added to normals that are not there.
  morphcl::OutputSpec with_normals = morphcl::make_output_spec(dir.file("normals.glb"), "", "s", mesh, 3);
  with_normals.normals = true;
  const std::vector<float> normals = random_frames<float>(rng, mesh, 3);
  write_all(with_normals, mesh, values, 3, 3, &normals);
  const std::string glb_normals = read_bytes(dir.file("normals.glb"));
  const std::string short_normals = dir.write("short.glb", edited_glb(glb_normals, [&](nlohmann::json& json) {
    json["accessors"][accessor_of(json, "NORMAL")]["count"] = 3;
  }));
  require_error([&] { morphcl::read_glb(short_normals); }, Exit::data,
                {"short.glb", "NORMAL has 3 values, POSITION 4"});
  // tinygltf sizes a file by seeking to its end, 2^63 - 1 bytes for a folder.
  std::filesystem::create_directory(dir.file("folder"));
  const std::string folder_uri = dir.write("uri.glb", edited_glb(glb, [&](nlohmann::json& json) {
    json["buffers"].push_back({{"uri", "folder"}, {"byteLength", 4}});
  }));
  require_error([&] { morphcl::read_glb(folder_uri); }, Exit::data, {"uri.glb", "not a regular file"});
  try {
    morphcl::read_glb(dir.file("folder"));
    FAIL("a folder read as a GLB file");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("folder") != std::string::npos);
  }
}

TEST_CASE("glb: malformed accessors, views and primitives name what is wrong", "[io]") {
  TempDir dir;
  const unsigned seed = test_seed(110);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const std::string glb = small_glb(dir, rng).bytes;
  const auto primitive = [](nlohmann::json& json) -> nlohmann::json& { return json["meshes"][0]["primitives"][0]; };
  const auto position = [&](nlohmann::json& json) { return primitive(json)["attributes"]["POSITION"].get<int>(); };
  // Each edit of the JSON chunk, and what the error must say besides the file's name.
  struct Case {
    const char* name;
    std::function<void(nlohmann::json&)> edit;
    std::vector<std::string> says;
  };
  const std::vector<Case> cases{
      {"two-primitives.glb",
       [&](nlohmann::json& j) {
         const nlohmann::json copy = primitive(j);
         j["meshes"][0]["primitives"].push_back(copy);
       },
       {"expected one mesh of one primitive"}},
      {"no-accessor.glb", [&](nlohmann::json& j) { primitive(j)["attributes"]["POSITION"] = 99; },
       {"POSITION: accessor 99 does not exist"}},
      {"view-no-buffer.glb",
       [&](nlohmann::json& j) { j["bufferViews"][j["accessors"][position(j)]["bufferView"].get<int>()]["buffer"] = 7; },
       {"POSITION: buffer view", "has no buffer"}},
      {"no-position.glb", [&](nlohmann::json& j) { primitive(j)["attributes"].erase("POSITION"); },
       {"the primitive has no POSITION"}},
      {"short-type.glb", [&](nlohmann::json& j) { j["accessors"][position(j)]["componentType"] = 5123; },
       {"POSITION (accessor", "expected VEC3 floats"}},
      {"scalar.glb", [&](nlohmann::json& j) { j["accessors"][position(j)]["type"] = "SCALAR"; },
       {"POSITION (accessor", "expected VEC3 floats"}},
      {"normalized.glb", [&](nlohmann::json& j) { j["accessors"][position(j)]["normalized"] = true; },
       {"POSITION (accessor", "expected VEC3 floats"}},
      {"no-view.glb", [&](nlohmann::json& j) { j["accessors"][position(j)].erase("bufferView"); },
       {"POSITION: accessor", "has no buffer view"}},
      {"target-no-position.glb", [&](nlohmann::json& j) { primitive(j)["targets"][1].erase("POSITION"); },
       {"morph target 1 has no POSITION"}},
      {"target-count.glb",
       [&](nlohmann::json& j) {
         const int accessor = primitive(j)["targets"][0]["POSITION"].get<int>();
         j["accessors"][accessor]["count"] = 3;
       },
       {"morph target 0 has a different vertex count"}},
      {"index-type.glb",
       [&](nlohmann::json& j) { j["accessors"][primitive(j)["indices"].get<int>()]["componentType"] = 5123; },
       {"expected triangle indices as unsigned 32-bit scalars"}},
  };
  for (const Case& c : cases) {
    INFO(c.name);
    const std::string path = dir.write(c.name, edited_glb(glb, c.edit));
    std::vector<std::string> says{path};
    says.insert(says.end(), c.says.begin(), c.says.end());
    try {
      morphcl::read_glb(path);
      FAIL_CHECK("no error");
    } catch (const Error& e) {
      INFO(e.what());
      CHECK(e.exit_code() == static_cast<int>(Exit::data));
      for (const std::string& part : says) CHECK(std::string(e.what()).find(part) != std::string::npos);
    }
  }
}
