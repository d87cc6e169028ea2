// GLB (glTF 2.0 binary) frames through tinygltf: frame 0 is the mesh, frame k is morph target k (P_k - P_0), and
// an animation of the mesh's weights turns one target fully on at each keyframe, LINEAR in between. The frame
// writer keeps every frame until finish(); the reader reads such files back. tinygltf's implementation is compiled
// here.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "io/format_writer.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl {
namespace detail {
namespace {

/// Appends `values` to the buffer as a tightly packed view and returns the view's index.
int add_view(tinygltf::Model& model, const void* values, std::size_t bytes, int target) {
  std::vector<unsigned char>& data = model.buffers[0].data;
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = data.size();
  view.byteLength = bytes;
  view.target = target;
  const auto* begin = static_cast<const unsigned char*>(values);
  data.insert(data.end(), begin, begin + bytes);
  model.bufferViews.push_back(view);
  return static_cast<int>(model.bufferViews.size() - 1);
}

/// An accessor of `count` float VEC3 (or SCALAR) values; with_bounds adds min/max, which glTF requires for POSITION
/// and animation inputs.
int add_float_accessor(tinygltf::Model& model, const std::vector<float>& values, int type, bool with_bounds,
                       int target) {
  const int components = type == TINYGLTF_TYPE_VEC3 ? 3 : 1;
  tinygltf::Accessor accessor;
  accessor.bufferView = add_view(model, values.data(), values.size() * sizeof(float), target);
  accessor.byteOffset = 0;
  accessor.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  accessor.count = values.size() / static_cast<std::size_t>(components);
  accessor.type = type;
  if (with_bounds && !values.empty()) {
    accessor.minValues.assign(static_cast<std::size_t>(components), 0.0);
    accessor.maxValues.assign(static_cast<std::size_t>(components), 0.0);
    for (std::size_t k = 0; k < values.size(); ++k) {
      const std::size_t c = k % static_cast<std::size_t>(components);
      const double v = values[k];
      if (k < static_cast<std::size_t>(components) || v < accessor.minValues[c]) accessor.minValues[c] = v;
      if (k < static_cast<std::size_t>(components) || v > accessor.maxValues[c]) accessor.maxValues[c] = v;
    }
  }
  model.accessors.push_back(accessor);
  return static_cast<int>(model.accessors.size() - 1);
}

/// Keeps every frame (float32) and makes the whole glTF 2.0 binary at the end.
class GlbBuilder {
 public:
  GlbBuilder(const Eigen::MatrixXi& faces, int n_vertices, bool normals);
  ~GlbBuilder();
  GlbBuilder(const GlbBuilder&) = delete;
  GlbBuilder& operator=(const GlbBuilder&) = delete;
  void add_frame(const FrameBlock& block, int f, double seconds);
  /// The .glb file's bytes.
  std::string bytes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct GlbBuilder::Impl {
  Eigen::MatrixXi faces;
  int n_vertices = 0;
  bool normals = false;
  std::vector<std::vector<float>> positions;  ///< per frame: #V by 3
  std::vector<std::vector<float>> normal_frames;
  std::vector<float> seconds;
};

GlbBuilder::GlbBuilder(const Eigen::MatrixXi& faces, int n_vertices, bool normals) : impl_(std::make_unique<Impl>()) {
  impl_->faces = faces;
  impl_->n_vertices = n_vertices;
  impl_->normals = normals;
}

GlbBuilder::~GlbBuilder() = default;

void GlbBuilder::add_frame(const FrameBlock& block, int f, double seconds) {
  std::vector<float> p(static_cast<std::size_t>(impl_->n_vertices) * 3);
  for (int i = 0; i < impl_->n_vertices; ++i)
    for (int c = 0; c < 3; ++c) p[static_cast<std::size_t>(i) * 3 + c] = static_cast<float>(block.at(f, i, c));
  impl_->positions.push_back(std::move(p));
  if (impl_->normals) {
    std::vector<float> n(static_cast<std::size_t>(impl_->n_vertices) * 3);
    for (int i = 0; i < impl_->n_vertices; ++i)
      for (int c = 0; c < 3; ++c) n[static_cast<std::size_t>(i) * 3 + c] = static_cast<float>(block.normal_at(f, i, c));
    impl_->normal_frames.push_back(std::move(n));
  }
  impl_->seconds.push_back(static_cast<float>(seconds));
}

std::string GlbBuilder::bytes() const {
  const Impl& s = *impl_;
  const std::size_t n_frames = s.positions.size();
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "morphcl";
  model.buffers.emplace_back();
  // Every frame's positions (and normals) twice (the base and a target), the faces, the animation: one allocation.
  const std::size_t frame_bytes = static_cast<std::size_t>(s.n_vertices) * 12 * (s.normals ? 2 : 1);
  model.buffers[0].data.reserve((n_frames + 1) * frame_bytes + static_cast<std::size_t>(s.faces.rows()) * 12 +
                                (n_frames + 1) * n_frames * 4 + 64);

  tinygltf::Primitive primitive;
  if (n_frames > 0) {
    primitive.attributes["POSITION"] =
        add_float_accessor(model, s.positions[0], TINYGLTF_TYPE_VEC3, true, TINYGLTF_TARGET_ARRAY_BUFFER);
    if (s.normals)
      primitive.attributes["NORMAL"] =
          add_float_accessor(model, s.normal_frames[0], TINYGLTF_TYPE_VEC3, false, TINYGLTF_TARGET_ARRAY_BUFFER);
  }
  if (s.faces.rows() > 0) {
    std::vector<std::uint32_t> indices(static_cast<std::size_t>(s.faces.rows()) * 3);
    std::uint32_t top = 0, bottom = std::numeric_limits<std::uint32_t>::max();
    for (Eigen::Index t = 0; t < s.faces.rows(); ++t)
      for (int c = 0; c < 3; ++c) {
        const auto v = static_cast<std::uint32_t>(s.faces(t, c));
        indices[static_cast<std::size_t>(t) * 3 + c] = v;
        top = std::max(top, v);
        bottom = std::min(bottom, v);
      }
    tinygltf::Accessor accessor;
    accessor.bufferView =
        add_view(model, indices.data(), indices.size() * sizeof(std::uint32_t), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    accessor.byteOffset = 0;
    accessor.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    accessor.count = indices.size();
    accessor.type = TINYGLTF_TYPE_SCALAR;
    accessor.minValues = {static_cast<double>(bottom)};
    accessor.maxValues = {static_cast<double>(top)};
    model.accessors.push_back(accessor);
    primitive.indices = static_cast<int>(model.accessors.size() - 1);
    primitive.mode = TINYGLTF_MODE_TRIANGLES;
  } else {
    primitive.mode = TINYGLTF_MODE_POINTS;
  }

  // Target k holds frame k less frame 0 (target 0 is all zeros), so weight k = 1 shows frame k exactly.
  std::vector<float> delta(static_cast<std::size_t>(s.n_vertices) * 3);
  for (std::size_t k = 0; k < n_frames; ++k) {
    std::map<std::string, int> target;
    for (std::size_t j = 0; j < delta.size(); ++j) delta[j] = s.positions[k][j] - s.positions[0][j];
    target["POSITION"] = add_float_accessor(model, delta, TINYGLTF_TYPE_VEC3, true, TINYGLTF_TARGET_ARRAY_BUFFER);
    if (s.normals) {
      for (std::size_t j = 0; j < delta.size(); ++j) delta[j] = s.normal_frames[k][j] - s.normal_frames[0][j];
      target["NORMAL"] = add_float_accessor(model, delta, TINYGLTF_TYPE_VEC3, false, TINYGLTF_TARGET_ARRAY_BUFFER);
    }
    primitive.targets.push_back(target);
  }

  tinygltf::Mesh mesh;
  mesh.name = "morph";
  mesh.primitives.push_back(primitive);
  mesh.weights.assign(n_frames, 0.0);
  if (n_frames > 0) mesh.weights[0] = 1.0;
  model.meshes.push_back(mesh);
  tinygltf::Node node;
  node.mesh = 0;
  node.name = "morph";
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  if (n_frames > 0) {
    // Keyframe k: weight k is 1, every other 0.
    std::vector<float> weights(n_frames * n_frames, 0.0f);
    for (std::size_t k = 0; k < n_frames; ++k) weights[k * n_frames + k] = 1.0f;
    tinygltf::AnimationSampler sampler;
    sampler.input = add_float_accessor(model, s.seconds, TINYGLTF_TYPE_SCALAR, true, 0);
    sampler.output = add_float_accessor(model, weights, TINYGLTF_TYPE_SCALAR, false, 0);
    sampler.interpolation = "LINEAR";
    tinygltf::AnimationChannel channel;
    channel.sampler = 0;
    channel.target_node = 0;
    channel.target_path = "weights";
    tinygltf::Animation animation;
    animation.name = "morph";
    animation.samplers.push_back(sampler);
    animation.channels.push_back(channel);
    model.animations.push_back(animation);
  }
  model.buffers[0].data.resize((model.buffers[0].data.size() + 3) / 4 * 4, 0);

  std::ostringstream out;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, out, false, true))
    throw Error(Exit::software, "tinygltf could not serialise the GLB file");
  return out.str();
}

class GlbWriter : public FormatWriter {
 public:
  using FormatWriter::FormatWriter;

  void start(OutFile&, bool) override {
    const FrameOutput& o = output_;
    glb_ = std::make_unique<GlbBuilder>(o.faces, o.n_vertices, o.spec.normals);
    if (o.n_frames > kGlbFrameWarning)
      std::fprintf(stderr,
                   "morphcl: warning: %s: %d frames become %d morph targets; many viewers handle only a few "
                   "hundred: PC2 or NPY suit long sequences\n",
                   o.spec.pattern.c_str(), o.n_frames, o.n_frames);
  }

  void append(OutFile&, const FrameBlock& block) override {
    for (int f = 0; f < block.n_frames; ++f) {
      const int frame = output_.global(block.first_frame + f);
      // Frame number k (1-based) at k / fps: scene frame k of a tool that starts at frame 1 shows frame k.
      glb_->add_frame(block, f, (frame + 1) / output_.spec.fps);
    }
  }

  void finish(OutFile& file) override { file.write(glb_->bytes()); }

 private:
  std::unique_ptr<GlbBuilder> glb_;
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
