// tinyobjloader as a second reader of OBJ text: the faces and the vertex count that read_obj gives must be those
// tinyobjloader reads from the same text. The library's reader is its own strict pass alone; the tests and the OBJ
// fuzz target hold it to this oracle.
#pragma once

#include <string>

#include "morphcl/shape.hpp"

namespace morphcl::testing {

/// "" when `shape` (read_obj's mesh from `text`) has the vertex count and the triangles, each face fanned from its
/// first corner, that tinyobjloader reads from the same text; else what differs. A skeleton ('l' elements alone)
/// is not compared: tinyobjloader misreads "l   1 2" (several spaces) as three vertices.
std::string tinyobj_disagreement(std::string text, const Shape& shape);

}  // namespace morphcl::testing
