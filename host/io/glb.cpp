// GLB (glTF 2.0 binary) frames: frame 0 is the mesh, frame k is morph target k (P_k - P_0), and an animation of
// the mesh's weights turns one target fully on at each keyframe, LINEAR in between. The frame writer streams the
// binary chunk as the frames come and keeps only frame 0; the reader reads such files back through tinygltf, whose
// implementation is compiled here.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "io/format_writer.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl {
namespace detail {
namespace {

/// One accessor of the file and the buffer view it has to itself: where its bytes lie in the binary chunk, and the
/// bounds glTF requires of POSITION attributes and animation inputs.
struct GlbAccessor {
  std::uint64_t offset = 0, bytes = 0;
  int target = 0;             ///< the view's target: 34962 vertices, 34963 indices, 0 none
  int component = kGlbFloat;  ///< kGlbFloat or kGlbUnsignedInt
  std::uint64_t count = 0;    ///< elements (VEC3 or SCALAR)
  bool vec3 = true;
  bool bounds = false;   ///< min and max are written
  bool bounded = false;  ///< min and max hold a value yet
  double min[3] = {0, 0, 0}, max[3] = {0, 0, 0};

  static constexpr int kGlbFloat = 5126, kGlbUnsignedInt = 5125;

  /// Takes `n` values (whole elements) into the bounds: each component's least and greatest, a NaN never one (the
  /// first element starts them).
  template <typename T>
  void add_bounds(const T* values, std::size_t n) {
    if (!bounds || n == 0) return;
    if (vec3) {
      add_bounds_of<T, 3>(values, n);
    } else {
      add_bounds_of<T, 1>(values, n);
    }
  }

 private:
  template <typename T, int kComponents>
  void add_bounds_of(const T* values, std::size_t n) {
    T lo[kComponents], hi[kComponents];
    for (int c = 0; c < kComponents; ++c) {
      lo[c] = bounded ? static_cast<T>(min[c]) : values[c];
      hi[c] = bounded ? static_cast<T>(max[c]) : values[c];
    }
    for (std::size_t k = 0; k < n; k += kComponents)
      for (int c = 0; c < kComponents; ++c) {
        const T v = values[k + static_cast<std::size_t>(c)];
        lo[c] = v < lo[c] ? v : lo[c];
        hi[c] = v > hi[c] ? v : hi[c];
      }
    for (int c = 0; c < kComponents; ++c) {
      min[c] = static_cast<double>(lo[c]);
      max[c] = static_cast<double>(hi[c]);
    }
    bounded = true;
  }
};

constexpr std::uint32_t kGlbMagic = 0x46546C67, kGlbJson = 0x4E4F534A, kGlbBin = 0x004E4942;
/// The widest shortest text of a double (24 characters): the bounds' place in the JSON reserved before the frames.
constexpr double kWidestNumber = -1.7976931348623157e+308;

void append_u32(std::string& out, std::uint32_t value) { append_little_endian(out, &value, 1); }

/// A glTF 2.0 binary written as the frames come: the JSON chunk's place is reserved at the start (its bounds, known
/// only at the end, as the widest numbers), the binary chunk follows frame by frame, and finish() writes the JSON,
/// padded with spaces to its place, over the start. Only frame 0 is kept (the targets are the frames less it).
/// Binary chunk: frame 0's positions [and normals], the faces' indices, then per frame its target's positions [and
/// normals], the keyframe times, and the weights' keyframes (n_frames by n_frames, one target on at a time).
class GlbWriter : public FormatWriter {
 public:
  using FormatWriter::FormatWriter;

  void start(OutFile& file, bool) override {
    const FrameOutput& o = output_;
    normals_ = o.spec.normals;
    const std::uint64_t n_frames = static_cast<std::uint64_t>(o.n_frames);
    const std::uint64_t vec3s = static_cast<std::uint64_t>(o.n_vertices);
    // The header's length field is 32 bits: known too large before the parts are laid out.
    const auto too_large = [&] {
      return Error(Exit::usage, o.spec.pattern + ": " + std::to_string(n_frames) + " frames of " +
                                    std::to_string(o.n_vertices) + " vertices make a GLB file over 4 GiB, which " +
                                    "glTF cannot hold: write PC2 or NPY, or fewer frames");
    };
    const double frames = static_cast<double>(n_frames), estimate =
        (frames + 1) * static_cast<double>(vec3s) * 12 * (normals_ ? 2 : 1) + frames * (frames + 1) * 4;
    if (estimate > static_cast<double>(std::numeric_limits<std::uint32_t>::max())) throw too_large();
    std::uint64_t offset = 0;
    const auto add = [&](std::uint64_t count, bool vec3, bool bounds, int target, int component) {
      GlbAccessor a;
      a.offset = offset;
      a.count = count;
      a.vec3 = vec3;
      a.bytes = count * (vec3 ? 12 : 4);
      a.bounds = bounds;
      a.target = target;
      a.component = component;
      offset += a.bytes;
      accessors_.push_back(a);
      return static_cast<int>(accessors_.size() - 1);
    };
    if (n_frames > 0) {
      position_ = add(vec3s, true, true, kVertices, GlbAccessor::kGlbFloat);
      if (normals_) normal_ = add(vec3s, true, false, kVertices, GlbAccessor::kGlbFloat);
    }
    if (o.faces.rows() > 0) indices_ = add(static_cast<std::uint64_t>(o.faces.rows()) * 3, false, true, kIndices,
                                               GlbAccessor::kGlbUnsignedInt);
    first_target_ = static_cast<int>(accessors_.size());
    for (std::uint64_t k = 0; k < n_frames; ++k) {
      add(vec3s, true, true, kVertices, GlbAccessor::kGlbFloat);
      if (normals_) add(vec3s, true, false, kVertices, GlbAccessor::kGlbFloat);
    }
    if (n_frames > 0) {
      times_ = add(n_frames, false, true, 0, GlbAccessor::kGlbFloat);
      add(n_frames * n_frames, false, false, 0, GlbAccessor::kGlbFloat);
    }
    bin_bytes_ = offset;  // every part a whole number of 4-byte values: no padding
    // The place of the JSON: every bound at its widest.
    for (GlbAccessor& a : accessors_) {
      if (!a.bounds) continue;
      a.bounded = true;
      std::fill(std::begin(a.min), std::end(a.min), kWidestNumber);
      std::fill(std::begin(a.max), std::end(a.max), kWidestNumber);
    }
    json_bytes_ = (json().size() + 3) / 4 * 4;
    for (GlbAccessor& a : accessors_) a.bounded = false;
    if (bin_bytes_ > std::numeric_limits<std::uint32_t>::max() - (12 + 8 + json_bytes_ + 8)) throw too_large();
    if (o.n_frames > kGlbFrameWarning)
      std::fprintf(stderr,
                   "morphcl: warning: %s: %d frames become %d morph targets; many viewers handle only a few "
                   "hundred: PC2 or NPY suit long sequences\n",
                   o.spec.pattern.c_str(), o.n_frames, o.n_frames);
    std::string head(12 + 8 + json_bytes_, ' ');
    append_u32(head, static_cast<std::uint32_t>(bin_bytes_));
    append_u32(head, kGlbBin);
    file.write(head);
  }

  void append(OutFile& file, const FrameBlock& block) override {
    for (int f = 0; f < block.n_frames; ++f) {
      if (frames_ >= output_.n_frames) writer_misuse("GLB: more frames than the run's " +
                                                     std::to_string(output_.n_frames));
      if (frames_ == 0) {
        frame_floats(block, f, false, nullptr, base_);
        write_floats(file, position_, base_);
        if (normals_) {
          frame_floats(block, f, true, nullptr, base_normals_);
          write_floats(file, normal_, base_normals_);
        }
        if (indices_ >= 0) write_indices(file);
      }
      // Target k holds frame k less frame 0 (target 0 is all zeros), so weight k = 1 shows frame k exactly.
      frame_floats(block, f, false, &base_, scratch_);
      write_floats(file, target_accessor(frames_), scratch_);
      if (normals_) {
        frame_floats(block, f, true, &base_normals_, scratch_);
        write_floats(file, target_accessor(frames_) + 1, scratch_);
      }
      ++frames_;
    }
  }

  void finish(OutFile& file) override {
    if (frames_ != output_.n_frames)
      writer_misuse("GLB: " + std::to_string(frames_) + " of " + std::to_string(output_.n_frames) + " frames");
    const std::size_t n = static_cast<std::size_t>(frames_);
    if (n == 0 && indices_ >= 0) write_indices(file);  // a run of no frames: the faces alone
    if (n > 0) {
      // Frame number k (1-based) at k / fps: scene frame k of a tool that starts at frame 1 shows frame k.
      std::vector<float> seconds(n);
      for (std::size_t k = 0; k < n; ++k)
        seconds[k] = static_cast<float>((output_.global(static_cast<int>(k)) + 1) / output_.spec.fps);
      write_floats(file, times_, seconds);
      // Keyframe k: weight k is 1, every other 0; a row at a time.
      std::vector<float> row(n);
      for (std::size_t k = 0; k < n; ++k) {
        std::fill(row.begin(), row.end(), 0.0f);
        row[k] = 1.0f;
        write(file, row.data(), n * sizeof(float));
      }
    }
    if (written_ != bin_bytes_) writer_misuse("GLB: " + std::to_string(written_) + " of " +
                                              std::to_string(bin_bytes_) + " binary bytes written");
    std::string text = json();
    if (text.size() > json_bytes_) writer_misuse("GLB: the JSON outgrew its place");
    text.resize(json_bytes_, ' ');
    std::string head;
    append_u32(head, kGlbMagic);
    append_u32(head, 2);
    append_u32(head, static_cast<std::uint32_t>(12 + 8 + json_bytes_ + 8 + bin_bytes_));
    append_u32(head, static_cast<std::uint32_t>(json_bytes_));
    append_u32(head, kGlbJson);
    file.write_at_start(head + text);
  }

 private:
  static constexpr int kVertices = 34962, kIndices = 34963;

  void write(OutFile& file, const void* bytes, std::size_t n) {
    if (host_is_little_endian()) {
      file.write(bytes, n);
    } else {
      std::string swapped;
      append_little_endian(swapped, static_cast<const std::uint32_t*>(bytes), n / 4);
      file.write(swapped);
    }
    written_ += n;
  }

  /// Frame f's positions (or normals) as float, less `base` where given, into `out`: one pass over float frames.
  static void frame_floats(const FrameBlock& block, int f, bool normals, const std::vector<float>* base,
                           std::vector<float>& out) {
    const std::size_t values = static_cast<std::size_t>(block.n_vertices) * 3;
    out.resize(values);
    const float* from = normals ? block.normals_f32 : (block.dim == 3 ? block.f32 : nullptr);
    const auto less = [&](std::size_t j, float v) { return base ? v - (*base)[j] : v; };
    if (from) {
      from += static_cast<std::size_t>(f) * values;
      for (std::size_t j = 0; j < values; ++j) out[j] = less(j, from[j]);
    } else {
      for (std::size_t j = 0; j < values; ++j) {
        const int i = static_cast<int>(j / 3), c = static_cast<int>(j % 3);
        out[j] = less(j, static_cast<float>(normals ? block.normal_at(f, i, c) : block.at(f, i, c)));
      }
    }
  }

  /// The accessor of frame k's target positions (its normals follow it).
  int target_accessor(int k) const { return first_target_ + k * (normals_ ? 2 : 1); }

  void write_floats(OutFile& file, int accessor, const std::vector<float>& values) {
    GlbAccessor& a = accessors_[static_cast<std::size_t>(accessor)];
    if (written_ != a.offset || values.size() * sizeof(float) != a.bytes)
      writer_misuse("GLB: accessor " + std::to_string(accessor) + " out of place");
    a.add_bounds(values.data(), values.size());
    write(file, values.data(), a.bytes);
  }

  void write_indices(OutFile& file) {
    GlbAccessor& a = accessors_[static_cast<std::size_t>(indices_)];
    const Eigen::MatrixXi& F = output_.faces;
    std::vector<std::uint32_t> indices(static_cast<std::size_t>(F.rows()) * 3);
    for (Eigen::Index t = 0; t < F.rows(); ++t)
      for (int c = 0; c < 3; ++c) indices[static_cast<std::size_t>(t) * 3 + c] = static_cast<std::uint32_t>(F(t, c));
    a.add_bounds(indices.data(), indices.size());
    write(file, indices.data(), a.bytes);
  }

  /// The JSON chunk's text (compact, keys in order) for the accessors as they stand.
  std::string json() const {
    std::string j = "{\"accessors\":[";
    const auto number = [&j](double v) { append_shortest(j, v); };
    const auto integer = [&j](std::uint64_t v) { j += std::to_string(v); };
    for (std::size_t i = 0; i < accessors_.size(); ++i) {
      const GlbAccessor& a = accessors_[i];
      if (i) j += ',';
      j += "{\"bufferView\":";
      integer(i);
      j += ",\"componentType\":";
      integer(static_cast<std::uint64_t>(a.component));
      j += ",\"count\":";
      integer(a.count);
      if (a.bounds && a.bounded) {
        const int components = a.vec3 ? 3 : 1;
        for (const auto& [key, values] : {std::pair<const char*, const double*>{",\"max\":[", a.max},
                                          std::pair<const char*, const double*>{",\"min\":[", a.min}}) {
          j += key;
          for (int c = 0; c < components; ++c) {
            if (c) j += ',';
            number(values[c]);
          }
          j += ']';
        }
      }
      j += a.vec3 ? ",\"type\":\"VEC3\"}" : ",\"type\":\"SCALAR\"}";
    }
    j += ']';
    if (times_ >= 0) {
      j += ",\"animations\":[{\"channels\":[{\"sampler\":0,\"target\":{\"node\":0,\"path\":\"weights\"}}],"
           "\"name\":\"morph\",\"samplers\":[{\"input\":";
      integer(static_cast<std::uint64_t>(times_));
      j += ",\"interpolation\":\"LINEAR\",\"output\":";
      integer(static_cast<std::uint64_t>(times_ + 1));
      j += "}]}]";
    }
    j += ",\"asset\":{\"generator\":\"morphcl\",\"version\":\"2.0\"},\"bufferViews\":[";
    for (std::size_t i = 0; i < accessors_.size(); ++i) {
      const GlbAccessor& a = accessors_[i];
      if (i) j += ',';
      j += "{\"buffer\":0,\"byteLength\":";
      integer(a.bytes);
      if (a.offset > 0) {
        j += ",\"byteOffset\":";
        integer(a.offset);
      }
      if (a.target) {
        j += ",\"target\":";
        integer(static_cast<std::uint64_t>(a.target));
      }
      j += '}';
    }
    j += "],\"buffers\":[{\"byteLength\":";
    integer(bin_bytes_);
    j += "}],\"meshes\":[{\"name\":\"morph\",\"primitives\":[{\"attributes\":{";
    if (position_ >= 0) {
      if (normal_ >= 0) {
        j += "\"NORMAL\":";
        integer(static_cast<std::uint64_t>(normal_));
        j += ',';
      }
      j += "\"POSITION\":";
      integer(static_cast<std::uint64_t>(position_));
    }
    j += '}';
    if (indices_ >= 0) {
      j += ",\"indices\":";
      integer(static_cast<std::uint64_t>(indices_));
    }
    j += indices_ >= 0 ? ",\"mode\":4" : ",\"mode\":0";
    const int n_frames = output_.n_frames;
    if (n_frames > 0) {
      j += ",\"targets\":[";
      for (int k = 0; k < n_frames; ++k) {
        const int target = target_accessor(k);
        if (k) j += ',';
        j += '{';
        if (normals_) {
          j += "\"NORMAL\":";
          integer(static_cast<std::uint64_t>(target + 1));
          j += ',';
        }
        j += "\"POSITION\":";
        integer(static_cast<std::uint64_t>(target));
        j += '}';
      }
      j += ']';
    }
    j += "}]";
    if (n_frames > 0) {
      j += ",\"weights\":[1";
      for (int k = 1; k < n_frames; ++k) j += ",0";
      j += ']';
    }
    j += "}],\"nodes\":[{\"mesh\":0,\"name\":\"morph\"}],\"scene\":0,\"scenes\":[{\"nodes\":[0]}]}";
    return j;
  }

  bool normals_ = false;
  std::vector<GlbAccessor> accessors_;
  int position_ = -1, normal_ = -1, indices_ = -1, first_target_ = 0, times_ = -1;
  std::uint64_t bin_bytes_ = 0, written_ = 0;
  std::size_t json_bytes_ = 0;
  int frames_ = 0;
  std::vector<float> base_, base_normals_, scratch_;
};

}  // namespace

std::unique_ptr<FormatWriter> make_glb_writer(const FrameOutput& output) { return std::make_unique<GlbWriter>(output); }

}  // namespace detail

namespace {

/// Accessor `index` as float values (count by components), checked against the model's views and buffers.
std::vector<double> float_values(const std::string& path, const tinygltf::Model& model, int index, int type,
                                 const std::string& what) {
  if (index < 0 || index >= static_cast<int>(model.accessors.size()))
    throw Error(Exit::data, path + ": " + what + ": accessor " + std::to_string(index) + " does not exist");
  const tinygltf::Accessor& a = model.accessors[static_cast<std::size_t>(index)];
  if (a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT || a.type != type || a.normalized)
    throw Error(Exit::data, path + ": " + what + " (accessor " + std::to_string(index) + "): expected " +
                                (type == TINYGLTF_TYPE_VEC3 ? "VEC3" : "SCALAR") + " floats");
  if (a.bufferView < 0 || a.bufferView >= static_cast<int>(model.bufferViews.size()))
    throw Error(Exit::data, path + ": " + what + ": accessor " + std::to_string(index) + " has no buffer view");
  const tinygltf::BufferView& view = model.bufferViews[static_cast<std::size_t>(a.bufferView)];
  if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size()))
    throw Error(Exit::data, path + ": " + what + ": buffer view " + std::to_string(a.bufferView) + " has no buffer");
  const std::vector<unsigned char>& data = model.buffers[static_cast<std::size_t>(view.buffer)].data;
  const std::size_t components = type == TINYGLTF_TYPE_VEC3 ? 3 : 1;
  const std::size_t stride = view.byteStride ? view.byteStride : components * 4;
  const std::size_t start = view.byteOffset + a.byteOffset;
  // Offsets, lengths and counts come from the file and may be near 2^64: every bound is checked by subtraction or
  // division, never by a sum or product that could wrap.
  const bool view_fits = view.byteOffset <= data.size() && view.byteLength <= data.size() - view.byteOffset;
  const std::size_t room = view_fits && a.byteOffset <= view.byteLength ? view.byteLength - a.byteOffset : 0;
  const bool fits = view_fits && a.byteOffset <= view.byteLength &&
                    (a.count == 0 || (components * 4 <= room && a.count - 1 <= (room - components * 4) / stride));
  if (!fits)
    throw Error(Exit::data, path + ": " + what + " (accessor " + std::to_string(index) + "): " +
                                std::to_string(a.count) + " values from byte " + std::to_string(start) +
                                " do not fit in buffer view " + std::to_string(a.bufferView) + " (" +
                                std::to_string(view.byteLength) + " bytes from byte " +
                                std::to_string(view.byteOffset) + " of a buffer of " + std::to_string(data.size()) +
                                ")");
  std::vector<double> values(a.count * components);
  for (std::size_t k = 0; k < a.count; ++k)
    for (std::size_t c = 0; c < components; ++c) {
      float v;
      std::memcpy(&v, data.data() + start + k * stride + c * 4, 4);
      if (!std::isfinite(v))
        throw Error(Exit::data, path + ": " + what + ": value " + std::to_string(k) + " is not finite");
      values[k * components + c] = v;
    }
  return values;
}

/// tinygltf's reader of the GLB file and of the buffers it names by URI, for regular files only: tinygltf takes a
/// file's size from seeking to its end, which for a folder is 2^63 - 1 bytes (then allocated).
bool read_regular_file(std::vector<unsigned char>* out, std::string* err, const std::string& file, void* user) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    if (err) *err += "not a regular file: " + file + "\n";
    return false;
  }
  return tinygltf::ReadWholeFile(out, err, file, user);
}

}  // namespace

FrameData read_glb(const std::string& path) {
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  {
    std::FILE* probe = std::fopen(path.c_str(), "rb");
    if (!probe) throw Error(Exit::no_input, "cannot open " + path + ": " + std::strerror(errno));
    std::fclose(probe);
  }
  loader.SetFsCallbacks(tinygltf::FsCallbacks{&tinygltf::FileExists, &tinygltf::ExpandFilePath, &read_regular_file,
                                              &tinygltf::WriteWholeFile, nullptr});
  if (!loader.LoadBinaryFromFile(&model, &err, &warn, path))
    throw Error(Exit::data, path + ": not a valid GLB file: " + (err.empty() ? warn : err));
  if (model.meshes.size() != 1 || model.meshes[0].primitives.size() != 1)
    throw Error(Exit::data, path + ": expected one mesh of one primitive, found " +
                                std::to_string(model.meshes.size()) + " meshes");
  const tinygltf::Primitive& primitive = model.meshes[0].primitives[0];
  const auto position = primitive.attributes.find("POSITION");
  if (position == primitive.attributes.end()) throw Error(Exit::data, path + ": the primitive has no POSITION");
  const std::vector<double> base = float_values(path, model, position->second, TINYGLTF_TYPE_VEC3, "POSITION");
  const auto normal = primitive.attributes.find("NORMAL");
  std::vector<double> base_normals;
  if (normal != primitive.attributes.end()) {
    base_normals = float_values(path, model, normal->second, TINYGLTF_TYPE_VEC3, "NORMAL");
    if (base_normals.size() != base.size())
      throw Error(Exit::data, path + ": NORMAL has " + std::to_string(base_normals.size() / 3) + " values, POSITION " +
                                  std::to_string(base.size() / 3));
  }

  FrameData out;
  out.n_vertices = static_cast<int>(base.size() / 3);
  out.n_frames = static_cast<int>(primitive.targets.size());
  for (int k = 0; k < out.n_frames; ++k) {
    const auto& target = primitive.targets[static_cast<std::size_t>(k)];
    const std::string name = "morph target " + std::to_string(k);
    const auto p = target.find("POSITION");
    if (p == target.end()) throw Error(Exit::data, path + ": " + name + " has no POSITION");
    const std::vector<double> d = float_values(path, model, p->second, TINYGLTF_TYPE_VEC3, name + " POSITION");
    if (d.size() != base.size()) throw Error(Exit::data, path + ": " + name + " has a different vertex count");
    for (std::size_t j = 0; j < d.size(); ++j) out.positions.push_back(base[j] + d[j]);
    if (!base_normals.empty()) {
      const auto n = target.find("NORMAL");
      if (n == target.end()) throw Error(Exit::data, path + ": " + name + " has no NORMAL");
      const std::vector<double> dn = float_values(path, model, n->second, TINYGLTF_TYPE_VEC3, name + " NORMAL");
      if (dn.size() != base.size()) throw Error(Exit::data, path + ": " + name + " NORMAL has a different count");
      for (std::size_t j = 0; j < dn.size(); ++j) out.normals.push_back(base_normals[j] + dn[j]);
    }
  }
  if (!model.animations.empty() && !model.animations[0].samplers.empty()) {
    out.times =
        float_values(path, model, model.animations[0].samplers[0].input, TINYGLTF_TYPE_SCALAR, "keyframe times");
    if (out.times.size() != static_cast<std::size_t>(out.n_frames))
      throw Error(Exit::data, path + ": " + std::to_string(out.times.size()) + " keyframe times for " +
                                  std::to_string(out.n_frames) + " morph targets, expected one per target");
  }
  if (primitive.indices >= 0) {
    if (primitive.indices >= static_cast<int>(model.accessors.size()))
      throw Error(Exit::data, path + ": the indices' accessor does not exist");
    const tinygltf::Accessor& a = model.accessors[static_cast<std::size_t>(primitive.indices)];
    if (a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT || a.type != TINYGLTF_TYPE_SCALAR || a.count % 3 != 0 ||
        a.bufferView < 0 || a.bufferView >= static_cast<int>(model.bufferViews.size()))
      throw Error(Exit::data, path + ": expected triangle indices as unsigned 32-bit scalars");
    const tinygltf::BufferView& view = model.bufferViews[static_cast<std::size_t>(a.bufferView)];
    if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size()))
      throw Error(Exit::data, path + ": the indices' buffer view " + std::to_string(a.bufferView) + " has no buffer");
    const std::vector<unsigned char>& data = model.buffers[static_cast<std::size_t>(view.buffer)].data;
    const std::size_t start = view.byteOffset + a.byteOffset;
    // As in float_values: no sum or product of the file's numbers that could wrap.
    if (view.byteOffset > data.size() || a.byteOffset > data.size() - view.byteOffset ||
        a.count > (data.size() - start) / 4)
      throw Error(Exit::data, path + ": the indices run past the buffer");
    out.faces.resize(static_cast<Eigen::Index>(a.count / 3), 3);
    for (std::size_t k = 0; k < a.count; ++k) {
      std::uint32_t v;
      std::memcpy(&v, data.data() + start + 4 * k, 4);
      if (v >= static_cast<std::uint32_t>(out.n_vertices))
        throw Error(Exit::data, path + ": index " + std::to_string(k) + " is " + std::to_string(v) + ", past the " +
                                    std::to_string(out.n_vertices) + " vertices");
      out.faces(static_cast<Eigen::Index>(k / 3), static_cast<Eigen::Index>(k % 3)) = static_cast<int>(v);
    }
  } else {
    out.faces.resize(0, 3);
  }
  return out;
}

}  // namespace morphcl
