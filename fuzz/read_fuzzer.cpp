// A libFuzzer target for one reader. This driver is compiled once; each target's executable adds target_name.cpp,
// which names its reader (obj, off, ply_ascii, ...) from the compile definition MORPHCL_FUZZ_TARGET.
// The readers take paths, so each input is written to a file of this process (in $TMPDIR, else /tmp; reused for
// every input, removed at exit) and read back through the public entry point. An Error is the expected answer to
// bad input. A finding is anything else: a crash or a sanitizer report, another exception escaping, a hang, memory
// beyond the limit, an Error saying "internal error" (Exit::software), or a result that breaks what io.hpp
// promises (the checks below abort with the broken promise), and for OBJ a mesh whose vertex count or faces
// tinyobjloader reads otherwise (tests/tinyobj_oracle.hpp). With MORPHCL_FUZZ_VERBOSE=1 in the environment, each
// Error's message is printed, so that `fuzz_obj FILE...` shows what the reader says about each file.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "morphcl/error.hpp"
#include "morphcl/io/io.hpp"
#include "morphcl/io/shard.hpp"
#include "tinyobj_oracle.hpp"

/// The reader this executable fuzzes (target_name.cpp).
extern const char morphcl_fuzz_target[];

namespace {

using morphcl::Error;

// Counts the readers are called with where they need one: a mask or onset file for 8 vertices, anchors among 8
// vertices, weights for 3 shapes.
constexpr int kVertices = 8;
constexpr int kShapes = 3;

[[noreturn]] void broken(const std::string& what) {
  std::fprintf(stderr, "morphcl fuzz (%s): %s\n", morphcl_fuzz_target, what.c_str());
  std::abort();
}

void expect(bool holds, const char* what) {
  if (!holds) broken(what);
}

template <typename Matrix>
bool all_finite(const Matrix& m) {
  for (Eigen::Index i = 0; i < m.size(); ++i)
    if (!std::isfinite(m.data()[i])) return false;
  return true;
}

void check_shape(const morphcl::Shape& shape, int dim) {
  // OBJ skeletons may be 2-D ('v x y' lines): the dimension is then the file's.
  if (shape.is_skeleton() && dim == 3 && shape.dim() == 2) dim = 2;
  expect(shape.dim() == dim, "a shape of the wrong dimension");
  expect(shape.n_vertices() >= (dim == 2 && !shape.is_skeleton() ? 3 : 1), "too few vertices");
  expect(all_finite(shape.V), "a coordinate that is not finite");
  if (dim == 2 && !shape.is_skeleton()) {
    expect(shape.n_faces() == 0, "a polygon with faces");
    return;
  }
  if (shape.is_tet_mesh()) {
    // Tetrahedra of four different vertices in range, no faces or segments.
    expect(shape.n_faces() == 0 && shape.n_segments() == 0 && shape.T.cols() == 4, "a tetrahedral mesh with faces");
    for (Eigen::Index k = 0; k < shape.T.size(); ++k)
      expect(shape.T.data()[k] >= 0 && shape.T.data()[k] < shape.n_vertices(), "a tetrahedron index out of range");
    for (Eigen::Index t = 0; t < shape.T.rows(); ++t)
      for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b) expect(shape.T(t, a) != shape.T(t, b), "a tetrahedron with a vertex twice");
    return;
  }
  if (shape.is_skeleton()) {
    // OBJ 'l' elements alone: segments between two different vertices, no faces.
    expect(shape.n_faces() == 0 && shape.E.cols() == 2 && shape.n_segments() >= 1, "a skeleton without segments");
    for (Eigen::Index k = 0; k < shape.E.size(); ++k)
      expect(shape.E.data()[k] >= 0 && shape.E.data()[k] < shape.n_vertices(), "a segment index out of range");
    for (Eigen::Index k = 0; k < shape.E.rows(); ++k) expect(shape.E(k, 0) != shape.E(k, 1), "a segment of no length");
    return;
  }
  expect(shape.n_faces() >= 1 && shape.F.cols() == 3, "a mesh without triangles");
  for (Eigen::Index k = 0; k < shape.F.size(); ++k)
    expect(shape.F.data()[k] >= 0 && shape.F.data()[k] < shape.n_vertices(), "a face index out of range");
}

/// finite: the format cannot hold NaN or infinity (NPY can). timed: one time per frame (GLB has times only with an
/// animation).
void check_frames(const morphcl::FrameData& frames, bool finite, bool timed = true) {
  expect(frames.n_frames >= 0 && frames.n_vertices >= 0, "a negative count");
  expect(frames.dim == 2 || frames.dim == 3, "a dimension other than 2 or 3");
  const auto values = static_cast<std::size_t>(frames.n_frames) * static_cast<std::size_t>(frames.n_vertices);
  expect(frames.positions.size() == values * static_cast<std::size_t>(frames.dim),
         "positions do not hold #frames x #V x dim values");
  expect(frames.normals.empty() || frames.normals.size() == values * 3, "normals do not hold #frames x #V x 3 values");
  expect(frames.times.size() == static_cast<std::size_t>(frames.n_frames) || (!timed && frames.times.empty()),
         "not one time per frame");
  expect(std::isfinite(frames.rate), "a rate that is not finite");
  for (const double t : frames.times) expect(std::isfinite(t), "a time that is not finite");
  if (finite) {
    for (const double v : frames.positions) expect(std::isfinite(v), "a position that is not finite");
    for (const double v : frames.normals) expect(std::isfinite(v), "a normal that is not finite");
  }
  expect(frames.faces.rows() == 0 || frames.faces.cols() == 3, "faces that are not triangles");
  for (Eigen::Index k = 0; k < frames.faces.size(); ++k)
    expect(frames.faces.data()[k] >= 0 && frames.faces.data()[k] < frames.n_vertices, "a face index out of range");
}

void check_mask(const Eigen::VectorXd& mask) {
  expect(mask.size() == kVertices, "not one mask value per vertex");
  for (Eigen::Index i = 0; i < mask.size(); ++i)
    expect(mask(i) >= 0.0 && mask(i) <= 1.0, "a mask value outside [0, 1]");
}

/// A shard's header as shard.hpp promises it: its range inside the run's selection, which increases within the run.
void check_shard(const morphcl::ShardInfo& s) {
  expect(s.index >= 1 && s.index <= s.count, "an index outside 1..count");
  expect(s.dim == 2 || s.dim == 3, "a dimension other than 2 or 3");
  expect(s.n_vertices >= 1 && s.fps > 0 && std::isfinite(s.fps), "a bad vertex count or frame rate");
  expect(s.first >= 0 && s.n_frames >= 1 && s.first + s.n_frames <= static_cast<int>(s.run_frames.size()),
         "a range outside the selection");
  for (std::size_t k = 0; k < s.run_frames.size(); ++k)
    expect(s.run_frames[k] >= 0 && s.run_frames[k] < s.n_total && (k == 0 || s.run_frames[k] > s.run_frames[k - 1]),
           "a selection that does not increase within the run");
  for (Eigen::Index k = 0; k < s.faces.size(); ++k)
    expect(s.faces.data()[k] >= 0 && s.faces.data()[k] < s.n_vertices, "a face index out of range");
  expect(s.frame_bytes ==
             static_cast<std::uint64_t>(s.n_vertices) * static_cast<std::uint64_t>(s.dim + (s.normals ? 3 : 0)) *
                 (s.precision == morphcl::Precision::f64 ? 8u : 4u),
         "a frame size that does not match the header");
}

void read_tetgen_pair(const std::string& path);
std::string read_input(const std::string& path);

/// An OBJ read as io.hpp promises, whose mesh tinyobjloader reads the same.
void read_obj_checked(const std::string& path) {
  const morphcl::Shape shape = morphcl::read_shape(path);
  check_shape(shape, 3);
  const std::string disagreement = morphcl::testing::tinyobj_disagreement(read_input(path), shape);
  if (!disagreement.empty()) broken("tinyobjloader reads the file otherwise: " + disagreement);
}

struct Target {
  const char* name;
  const char* extension;
  void (*read)(const std::string& path);
};

const Target kTargets[] = {
    {"obj", "obj", [](const std::string& p) { read_obj_checked(p); }},
    {"off", "off", [](const std::string& p) { check_shape(morphcl::read_shape(p), 3); }},
    {"ply_ascii", "ply", [](const std::string& p) { check_shape(morphcl::read_shape(p), 3); }},
    {"ply_binary", "ply", [](const std::string& p) { check_shape(morphcl::read_shape(p), 3); }},
    {"polygon", "txt", [](const std::string& p) { check_shape(morphcl::read_shape(p), 2); }},
    {"mask", "txt", [](const std::string& p) { check_mask(morphcl::read_mask(p, kVertices)); }},
    // The command line reads --onset files with the mask reader; their seeds differ.
    {"onset", "txt", [](const std::string& p) { check_mask(morphcl::read_mask(p, kVertices)); }},
    {"anchors", "txt",
     [](const std::string& p) {
       const std::vector<int> indices = morphcl::read_indices(p, kVertices);
       expect(!indices.empty(), "no anchors");
       for (const int i : indices) expect(i >= 0 && i < kVertices, "an anchor out of range");
     }},
    {"weights", "txt",
     [](const std::string& p) {
       const Eigen::MatrixXd w = morphcl::read_weights(p, kShapes);
       expect(w.rows() >= 1 && w.cols() == kShapes, "weights of the wrong size");
       expect(all_finite(w), "a weight that is not finite");
     }},
    {"pc2", "pc2", [](const std::string& p) { check_frames(morphcl::read_frames(p), true); }},
    {"mdd", "mdd", [](const std::string& p) { check_frames(morphcl::read_frames(p), true); }},
    // NPY may hold NaN or infinity (numpy writes them); the reader passes them on.
    {"npy", "npy", [](const std::string& p) { check_frames(morphcl::read_frames(p), false); }},
    {"usda", "usda", [](const std::string& p) { check_frames(morphcl::read_frames(p), true); }},
    {"glb", "glb", [](const std::string& p) { check_frames(morphcl::read_frames(p), true, false); }},
    {"shard", "shard-1-of-1", [](const std::string& p) { check_shard(morphcl::read_shard_info(p)); }},
    {"msh", "msh", [](const std::string& p) { check_shape(morphcl::read_shape(p), 3); }},
    {"medit", "mesh", [](const std::string& p) { check_shape(morphcl::read_shape(p), 3); }},
    // A .vtu without tetrahedra gives its triangles.
    {"vtu", "vtu", [](const std::string& p) { check_shape(morphcl::read_shape(p), 3); }},
    // One input holds both files of the pair (read_tetgen_pair).
    {"tetgen", "tetgen", [](const std::string& p) { read_tetgen_pair(p); }},
};

const Target& target() {
  static const Target* chosen = [] {
    for (const Target& t : kTargets)
      if (std::strcmp(t.name, morphcl_fuzz_target) == 0) return &t;
    broken("no such target");
  }();
  return *chosen;
}

/// This process's input file, named once (and never destroyed, so that the exit handler can still remove it).
const std::string& input_path() {
  static const std::string& path = *new std::string([] {
    const char* dir = std::getenv("TMPDIR");
    std::string p = (dir && *dir) ? dir : "/tmp";
    p += "/morphcl-fuzz-" + std::string(target().name) + "-" + std::to_string(::getpid()) + "." + target().extension;
    return p;
  }());
  static const bool removed_at_exit = std::atexit([] { ::unlink(input_path().c_str()); }) == 0;
  (void)removed_at_exit;
  return path;
}

int open_file(const std::string& path) {
  const int opened = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0600);
  if (opened < 0) broken("cannot create " + path + ": " + std::strerror(errno));
  return opened;
}

/// Replaces the file's bytes with `data`. The file stays open for the whole run and is overwritten in place, then
/// cut to the input's size: truncating it to zero before each write would make ext4 flush it to disk at every close
/// (its replace-by-truncate heuristic), which costs far more than a read.
void write_file(int fd, const std::string& path, const std::uint8_t* data, std::size_t size) {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::pwrite(fd, data + done, size - done, static_cast<off_t>(done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) broken("cannot write " + path + ": " + std::strerror(errno));
    done += static_cast<std::size_t>(n);
  }
  if (::ftruncate(fd, static_cast<off_t>(size)) != 0) broken("cannot resize " + path + ": " + std::strerror(errno));
}

void write_input(const std::uint8_t* data, std::size_t size) {
  static const int fd = open_file(input_path());
  write_file(fd, input_path(), data, size);
}

/// The input file's bytes.
std::string read_input(const std::string& path) {
  std::string bytes;
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) broken("cannot read " + path);
  char buffer[1 << 14];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, file)) > 0;) bytes.append(buffer, n);
  std::fclose(file);
  return bytes;
}

/// TetGen's pair from one input: the .node file's text, then, after a line "%ele", the .ele file's (an input
/// without that line is a .node file beside an empty .ele). The two files sit beside the input file, under its name
/// with -pair.node and -pair.ele, written in place like it and removed at exit; the pair is read through the .ele
/// when the input's first byte is odd, so that both ways in are fuzzed.
void read_tetgen_pair(const std::string& path) {
  static const std::string stem = path.substr(0, path.rfind('.')) + "-pair";
  static const std::string node_path = stem + ".node", ele_path = stem + ".ele";
  static const int node_fd = open_file(node_path), ele_fd = open_file(ele_path);
  static const bool removed_at_exit = std::atexit([] {
    ::unlink(node_path.c_str());
    ::unlink(ele_path.c_str());
  }) == 0;
  (void)removed_at_exit;
  const std::string bytes = read_input(path);
  const std::string mark = "\n%ele\n";
  const std::size_t split = bytes.find(mark);
  const std::string node = split == std::string::npos ? bytes : bytes.substr(0, split + 1);
  const std::string ele = split == std::string::npos ? std::string() : bytes.substr(split + mark.size());
  const auto as_bytes = [](const std::string& text) { return reinterpret_cast<const std::uint8_t*>(text.data()); };
  write_file(node_fd, node_path, as_bytes(node), node.size());
  write_file(ele_fd, ele_path, as_bytes(ele), ele.size());
  const bool through_ele = !bytes.empty() && (static_cast<unsigned char>(bytes[0]) & 1u) != 0;
  check_shape(morphcl::read_shape(through_ele ? ele_path : node_path), 3);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  write_input(data, size);
  try {
    target().read(input_path());
  } catch (const Error& e) {
    static const bool verbose = [] {
      const char* v = std::getenv("MORPHCL_FUZZ_VERBOSE");
      return v && *v && std::strcmp(v, "0") != 0;
    }();
    if (verbose) std::fprintf(stderr, "morphcl fuzz: exit %d: %s\n", e.exit_code(), e.what());
    if (e.code() == morphcl::Exit::software) broken(std::string("an internal error: ") + e.what());
  }
  return 0;
}
