// GLB: what tinygltf reads of our files, and malformed files (sizes, buffers, accessors, views, primitives).
#include "test_io_support.hpp"

// The library holds tinygltf's implementation, built with these options: the declarations must match them.
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

#include <nlohmann/json.hpp>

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
  // The animation: keyframe k (0-based) at (k + 1) / fps turns target k fully on, so that frame number k + 1 lands
  // on scene frame k + 1 of a tool whose timeline starts at 1.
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
  CHECK(input.minValues[0] == Approx(1 / 30.0));
  CHECK(input.maxValues[0] == Approx(n_frames / 30.0));
  for (int k = 0; k < n_frames; ++k) CHECK(times[static_cast<std::size_t>(k)] == Approx((k + 1) / 30.0));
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

namespace {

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

TEST_CASE("glb: frames stream into the file: chunk lengths and padding, points alone, one frame, too large for 32 bits",
          "[io]") {
  TempDir dir;
  const unsigned seed = test_seed(110);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const auto word_at = [](const std::string& bytes, std::size_t at) {
    std::uint32_t value = 0;
    std::memcpy(&value, bytes.data() + at, 4);
    return value;
  };
  for (const int n_frames : {1, 3, 17}) {
    for (const bool faces : {true, false}) {
      INFO(n_frames << " frames, " << (faces ? "a mesh" : "points"));
      Shape shape = random_shape(rng, 7, 3);
      if (!faces) shape.F.resize(0, 3);
      const std::vector<float> values = random_frames<float>(rng, shape, n_frames);
      const std::string path = dir.file("s" + std::to_string(n_frames) + (faces ? "m" : "p") + ".glb");
      write_all(morphcl::make_output_spec(path, "", "s", shape, n_frames), shape, values, n_frames, 2);
      const std::string bytes = read_bytes(path);
      // Header, JSON chunk (padded with spaces to 4 bytes), binary chunk: the lengths add up to the file's.
      REQUIRE(bytes.size() > 28);
      CHECK(bytes.substr(0, 4) == "glTF");
      CHECK(word_at(bytes, 8) == bytes.size());
      const std::uint32_t json_length = word_at(bytes, 12);
      CHECK(json_length % 4 == 0);
      CHECK(bytes.substr(16, 4) == "JSON");
      REQUIRE(20 + json_length + 8 <= bytes.size());
      const std::string json_text = bytes.substr(20, json_length);
      const nlohmann::json json = nlohmann::json::parse(json_text);
      CHECK(json_text.find_last_not_of(' ') + 1 == json_text.find_last_of('}') + 1);
      const std::uint32_t bin_length = word_at(bytes, 20 + json_length);
      CHECK(bytes.substr(24 + json_length, 4) == std::string("BIN\0", 4));
      CHECK(28 + json_length + bin_length == bytes.size());
      CHECK(json["buffers"][0]["byteLength"].get<std::uint64_t>() == bin_length);
      CHECK(json["meshes"][0]["primitives"][0]["mode"].get<int>() == (faces ? 4 : 0));
      CHECK(json["meshes"][0]["primitives"][0].contains("indices") == faces);
      // Every view lies inside the chunk, one after another.
      std::uint64_t end = 0;
      for (const auto& view : json["bufferViews"]) {
        CHECK(view.value("byteOffset", std::uint64_t{0}) == end);
        end += view["byteLength"].get<std::uint64_t>();
      }
      CHECK(end == bin_length);
      // tinygltf loads it, and the frames read back.
      tinygltf::Model model;
      tinygltf::TinyGLTF loader;
      std::string err, warn;
      CHECK(loader.LoadBinaryFromFile(&model, &err, &warn, path));
      INFO(err << warn);
      const morphcl::FrameData back = morphcl::read_glb(path);
      REQUIRE(back.n_frames == n_frames);
      REQUIRE(back.positions.size() == values.size());
      double worst = 0, scale = 0;
      for (std::size_t k = 0; k < values.size(); ++k) {
        worst = std::max(worst, std::abs(back.positions[k] - static_cast<double>(values[k])));
        scale = std::max(scale, std::abs(static_cast<double>(values[k])));
      }
      CHECK(worst <= kGlbTolerance * scale);
    }
  }
  // A run of no frames: the faces alone, which tinygltf reads.
  {
    const Shape shape = random_shape(rng, 7, 3);
    const std::string path = dir.file("none.glb");
    morphcl::FrameWriter writer(morphcl::make_output_spec(path, "", "s", shape, 0), shape, 0);
    writer.finish();
    tinygltf::Model model;
    tinygltf::TinyGLTF loader;
    std::string err, warn;
    CHECK(loader.LoadBinaryFromFile(&model, &err, &warn, path));
    INFO(err << warn);
    REQUIRE(model.accessors.size() == 1);
    CHECK(model.accessors[0].count == static_cast<std::size_t>(shape.n_faces()) * 3);
    CHECK(model.animations.empty());
  }
  // 3 000 frames of 150 000 vertices are 5.4 GB of targets: refused before a frame is computed, nothing left.
  TempDir big;
  const Shape large = random_shape(rng, 150000, 3);
  const std::string path = big.file("big.glb");
  require_error([&] { morphcl::FrameWriter(morphcl::make_output_spec(path, "", "s", large, 3000), large, 3000); },
                Exit::usage, {"big.glb", "over 4 GiB"});
  CHECK(big.list().empty());
}
