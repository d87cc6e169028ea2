#include "tinyobj_oracle.hpp"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <cstddef>
#include <istream>
#include <streambuf>
#include <string_view>
#include <vector>

#include "io/parse.hpp"

namespace morphcl::testing {
namespace {

/// A stream buffer over a string's characters, read in place.
class TextBuffer : public std::streambuf {
 public:
  explicit TextBuffer(std::string& text) { setg(text.data(), text.data(), text.data() + text.size()); }
};

}  // namespace

std::string tinyobj_disagreement(std::string text, const Shape& shape) {
  if (shape.is_skeleton()) return "";
  // Lines tinyobjloader must not see, all of them elements read_obj leaves out of a mesh: vertex weights ('vw': it
  // converts a joint id to int unchecked, undefined behaviour beyond int's range), polylines ('l', loose edges)
  // and points ('p'; it refuses a zero index in either). Blanked in place, so that every other line keeps its
  // number.
  std::vector<std::string_view> tokens;
  std::string_view line;
  for (detail::LineCursor lines(text); lines.next(line);) {
    detail::split(line, tokens);
    if (!tokens.empty() && (tokens[0] == "vw" || tokens[0] == "l" || tokens[0] == "p"))
      std::fill_n(text.begin() + (line.data() - text.data()), line.size(), ' ');
  }
  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warnings, errors;
  TextBuffer buffer(text);
  std::istream stream(&buffer);
  if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warnings, &errors, &stream, nullptr, false, false))
    return "tinyobjloader failed: " + errors;
  if (attrib.vertices.size() != static_cast<std::size_t>(shape.V.size()))
    return "tinyobjloader read " + std::to_string(attrib.vertices.size() / 3) + " vertices, read_obj " +
           std::to_string(shape.n_vertices());
  std::vector<int> triangles;
  for (const tinyobj::shape_t& s : shapes) {
    std::size_t offset = 0;
    for (const unsigned int count : s.mesh.num_face_vertices) {
      if (offset + count > s.mesh.indices.size()) return "a face of tinyobjloader's is cut short";
      for (std::size_t k = 1; k + 1 < count; ++k) {
        triangles.push_back(s.mesh.indices[offset].vertex_index);
        triangles.push_back(s.mesh.indices[offset + k].vertex_index);
        triangles.push_back(s.mesh.indices[offset + k + 1].vertex_index);
      }
      offset += count;
    }
  }
  if (triangles.size() != static_cast<std::size_t>(shape.F.size()))
    return "tinyobjloader read " + std::to_string(triangles.size() / 3) + " triangles, read_obj " +
           std::to_string(shape.n_faces());
  for (std::size_t t = 0; t < triangles.size() / 3; ++t) {
    for (int c = 0; c < 3; ++c) {
      if (triangles[3 * t + static_cast<std::size_t>(c)] != shape.F(static_cast<Eigen::Index>(t), c))
        return "triangle " + std::to_string(t) + " differs: tinyobjloader's corner " + std::to_string(c) + " is " +
               std::to_string(triangles[3 * t + static_cast<std::size_t>(c)]) + ", read_obj's " +
               std::to_string(shape.F(static_cast<Eigen::Index>(t), c));
    }
  }
  return "";
}

}  // namespace morphcl::testing
