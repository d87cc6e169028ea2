// NPY: the header and data numpy expects, numpy reading the PC2, MDD and NPY layouts, and malformed shapes.
#include "test_io_support.hpp"

namespace {

std::string npy_dict(const std::string& bytes) {
  REQUIRE(bytes.size() >= 10);
  const std::size_t length =
      static_cast<unsigned char>(bytes[8]) | static_cast<std::size_t>(static_cast<unsigned char>(bytes[9])) << 8;
  REQUIRE(bytes.size() >= 10 + length);
  return bytes.substr(10, length);
}

/// python3 with numpy, if there is one: $MORPHCL_PYTHON first, then python3 on the PATH.
std::string python_with_numpy() {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("MORPHCL_PYTHON")) candidates.emplace_back(env);
  candidates.emplace_back("python3");
  for (const std::string& python : candidates) {
    if (std::system((python + " -c \"import numpy\" > /dev/null 2>&1").c_str()) == 0) return python;
  }
  return "";
}

template <typename T>
void check_npy(const Shape& shape) {
  TempDir dir;
  constexpr int n_frames = 7;
  const std::vector<T> values = moving_frames<T>(shape, n_frames);
  const std::string path = dir.file("frames.npy");
  const morphcl::OutputSpec spec = morphcl::make_output_spec(path, "", "s", shape, n_frames);
  REQUIRE(spec.format == FrameFormat::npy);
  {
    morphcl::FrameWriter writer(spec, shape, n_frames);
    write_in_blocks(writer, values, shape, n_frames, 3);
    REQUIRE(parts_of(dir, "frames.npy").size() == 1);
    REQUIRE_FALSE(fs::exists(path));
    REQUIRE(writer.finish() == std::vector<std::string>{path});
  }
  REQUIRE(dir.list() == std::vector<std::string>{"frames.npy"});

  const std::string bytes = read_bytes(path);
  REQUIRE(bytes.compare(0, 8, std::string("\x93NUMPY\x01\x00", 8)) == 0);
  const std::string dict = npy_dict(bytes);
  const std::string descr = std::is_same_v<T, float> ? "<f4" : "<f8";
  const std::string shape_text = "(" + std::to_string(n_frames) + ", " + std::to_string(shape.n_vertices()) + ", " +
                                 std::to_string(shape.dim()) + ")";
  REQUIRE(dict.substr(0, dict.find('}') + 1) ==
          "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shape_text + ", }");
  REQUIRE(dict.back() == '\n');
  REQUIRE(dict.find_first_not_of(' ', dict.find('}') + 1) == dict.size() - 1);
  REQUIRE((10 + dict.size()) % 64 == 0);
  REQUIRE(bytes.size() == 10 + dict.size() + values.size() * sizeof(T));
  std::vector<T> data(values.size());
  std::memcpy(data.data(), bytes.data() + 10 + dict.size(), values.size() * sizeof(T));
  REQUIRE(data == values);

  const std::string python = python_with_numpy();
  if (python.empty()) {
    morphcl_test::skip("python3 with numpy not found (set MORPHCL_PYTHON to one): numpy.load is not checked");
    return;
  }
  const std::string script = dir.write("load.py",
                                       "import sys, numpy\n"
                                       "a = numpy.load(sys.argv[1])\n"
                                       "with open(sys.argv[2], 'w') as out:\n"
                                       "    out.write(a.dtype.str + '\\n')\n"
                                       "    out.write(' '.join(str(n) for n in a.shape) + '\\n')\n"
                                       "    for x in a.ravel(): out.write(repr(float(x)) + '\\n')\n");
  const std::string result = dir.file("result.txt");
  REQUIRE(std::system((python + " " + script + " " + path + " " + result).c_str()) == 0);
  std::istringstream lines(read_bytes(result));
  std::string dtype;
  int frames = 0;
  int vertices = 0;
  int dim = 0;
  lines >> dtype >> frames >> vertices >> dim;
  CHECK(dtype == descr);
  CHECK(frames == n_frames);
  CHECK(vertices == shape.n_vertices());
  CHECK(dim == shape.dim());
  for (const T expected : values) {
    std::string token;
    REQUIRE(lines >> token);
    double value = 0.0;
    REQUIRE(std::from_chars(token.data(), token.data() + token.size(), value).ec == std::errc());
    REQUIRE(value == static_cast<double>(expected));
  }
}

}  // namespace

TEST_CASE("writer: NPY files have the header and data numpy expects", "[io]") {
  REQUIRE(little_endian_host());
  check_npy<float>(Mesh().shape("pyramid.obj"));
  check_npy<double>(Mesh().shape("pyramid.obj"));
  check_npy<double>(test_polygon());
}

namespace {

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
                    "assert abs(times[0] - 1 / 24.0) < 1e-6 and abs(times[-1] - frames / 24.0) < 1e-6\n"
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

}  // namespace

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
