// Gmsh MSH: the reader of ASCII 2.2 and 4.1 files (their nodes and 4-node tetrahedra) and the frame writer (ASCII
// 2.2, one file per frame).
#include <algorithm>
#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "io/format_writer.hpp"
#include "io/parse.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl {
namespace {

using detail::fail_at;
using detail::fail_in;
using detail::integer_at;
using detail::max_count;
using detail::number_at;
using detail::quote_token;

constexpr long long kTetrahedron = 4;  // Gmsh's element type of a 4-node tetrahedron

/// A tetrahedron as the file gives it: node tags, resolved to vertices once every node is known.
struct TaggedTet {
  long long tags[4];
  long long element;  ///< the element's tag, for messages
  long line;
};

class MshReader {
 public:
  MshReader(const std::string& path, const std::string& text) : path_(path), text_(text), lines_(text) {}

  Shape read() {
    if (detail::is_blank(text_)) fail_in(path_, "the file is empty");
    bool format_seen = false;
    while (next()) {
      const std::string_view head = tokens_[0];
      if (head.size() < 2 || head[0] != '$') {
        fail(format_seen ? "expected a section such as $Nodes or $Elements, found " + quote_token(head)
                         : "expected $MeshFormat, found " + quote_token(head));
      }
      const std::string_view name = head.substr(1);
      if (!format_seen) {
        if (name != "MeshFormat") fail("expected $MeshFormat first, found " + quote_token(head));
        mesh_format();
        format_seen = true;
      } else if (name == "MeshFormat") {
        fail("a second $MeshFormat section");
      } else if (name == "Nodes") {
        if (nodes_seen_) fail("a second $Nodes section (the mesh's nodes must be in one)");
        nodes_seen_ = true;
        version_ == 2 ? nodes_v2() : nodes_v4();
        end_section("Nodes");
      } else if (name == "Elements") {
        if (elements_seen_) fail("a second $Elements section (the mesh's elements must be in one)");
        elements_seen_ = true;
        version_ == 2 ? elements_v2() : elements_v4();
        end_section("Elements");
      } else if (name.substr(0, 3) == "End") {
        fail("unexpected " + quote_token(head) + " without its $" + std::string(name.substr(3)));
      } else {
        skip_section(name);
      }
    }
    if (!format_seen) fail_in(path_, "no $MeshFormat section: expected a Gmsh .msh file");
    if (!nodes_seen_) fail_in(path_, "no $Nodes section");
    if (!elements_seen_) fail_in(path_, "no $Elements section");
    if (tets_.empty()) {
      fail_in(path_, "no tetrahedra: of its " + std::to_string(other_elements_) +
                         " elements none is a 4-node tetrahedron (element type 4), which is what morphcl reads "
                         "from a .msh file");
    }
    std::vector<int> corners;
    corners.reserve(tets_.size() * 4);
    for (std::size_t t = 0; t < tets_.size(); ++t) {
      const TaggedTet& tet = tets_[t];
      const std::string what =
          "tetrahedron " + std::to_string(t) + " (element " + std::to_string(tet.element) + ")";
      int vertices[4];
      for (int c = 0; c < 4; ++c) {
        const auto found = index_of_.find(tet.tags[c]);
        if (found == index_of_.end()) {
          fail_at(path_, tet.line,
                  "node " + std::to_string(tet.tags[c]) + " of " + what + " is not among the $Nodes");
        }
        vertices[c] = found->second;
      }
      const int repeated = detail::repeated_corner(vertices);
      if (repeated >= 0) {
        fail_at(path_, tet.line,
                what + " names vertex " + std::to_string(repeated) + " (node " +
                    std::to_string(tag_of_[static_cast<std::size_t>(repeated)]) + ") twice");
      }
      corners.insert(corners.end(), vertices, vertices + 4);
    }
    return detail::make_tet_shape(path_, coords_, corners);
  }

 private:
  /// The next line that is not blank, as tokens (a .msh file has no comments outside $Comments).
  bool next() {
    std::string_view line;
    while (lines_.next(line)) {
      detail::split(line, tokens_);
      if (!tokens_.empty()) return true;
    }
    tokens_.clear();
    return false;
  }
  /// The next line inside section `name`, which must not end here.
  void next_in(const char* name, const std::string& expected) {
    if (!next()) {
      fail_at(path_, lines_.number(), "the file ends inside $" + std::string(name) + ", expected " + expected);
    }
    if (tokens_[0].size() > 1 && tokens_[0][0] == '$') {
      fail("expected " + expected + " in $" + name + ", found " + quote_token(tokens_[0]));
    }
  }
  [[noreturn]] void fail(const std::string& what) const { fail_at(path_, lines_.number(), what); }
  long long integer(std::size_t k, const std::string& what, long long lowest, long long highest) const {
    return integer_at(path_, lines_.number(), tokens_[k], what, lowest, highest);
  }
  void expect_tokens(std::size_t n, const std::string& what) const {
    if (tokens_.size() < n) {
      fail("expected " + what + " (" + std::to_string(n) + " values), found " + std::to_string(tokens_.size()));
    }
  }

  void end_section(const char* name) {
    const std::string end = "$End" + std::string(name);
    if (!next()) fail_at(path_, lines_.number(), "the file ends before " + end);
    if (tokens_[0] != end) fail("expected " + end + ", found " + quote_token(tokens_[0]));
  }

  void skip_section(std::string_view name) {
    const long start = lines_.number();
    const std::string end = "$End" + std::string(name);
    while (next()) {
      if (tokens_[0] == end) return;
    }
    fail_at(path_, start, "the section $" + std::string(name) + " has no " + end);
  }

  void mesh_format() {
    next_in("MeshFormat", "'version file-type data-size'");
    expect_tokens(3, "'version file-type data-size'");
    const std::string_view version = tokens_[0];
    if (version == "2" || version == "2.0" || version == "2.1" || version == "2.2") {
      version_ = 2;
    } else if (version == "4.1") {
      version_ = 4;
    } else if (version == "4" || version == "4.0") {
      fail("MSH version 4.0 is not read: expected 2.2 or 4.1 (Gmsh writes 4.1 by default)");
    } else {
      fail("MSH version " + quote_token(version) + " is not read: expected 2.2 or 4.1");
    }
    const long long file_type = integer(1, "the file type", 0, 1);
    if (file_type == 1) {
      fail("a binary .msh file: morphcl reads ASCII .msh only (in Gmsh, save with Mesh.Binary = 0)");
    }
    integer(2, "the data size", 0, 64);
    end_section("MeshFormat");
  }

  void add_node(long long tag, const std::string_view* xyz) {
    const auto index = static_cast<int>(tag_of_.size());
    if (!index_of_.emplace(tag, index).second) fail("node " + std::to_string(tag) + " is given twice");
    tag_of_.push_back(tag);
    const std::string what = "node " + std::to_string(tag);
    for (int c = 0; c < 3; ++c) coords_.push_back(number_at(path_, lines_.number(), xyz[c], what));
  }

  void nodes_v2() {
    next_in("Nodes", "the node count");
    const long long n = integer(0, "the node count", 0, max_count);
    for (long long k = 0; k < n; ++k) {
      next_in("Nodes", "node " + std::to_string(k) + " of " + std::to_string(n) + " ('tag x y z')");
      if (tokens_.size() != 4) {
        fail("expected 'tag x y z' for node " + std::to_string(k) + ", found " + std::to_string(tokens_.size()) +
             " values");
      }
      add_node(integer(0, "the node tag", 1, max_count), &tokens_[1]);
    }
  }

  void nodes_v4() {
    next_in("Nodes", "'numEntityBlocks numNodes minNodeTag maxNodeTag'");
    expect_tokens(4, "'numEntityBlocks numNodes minNodeTag maxNodeTag'");
    const long long blocks = integer(0, "the block count", 0, max_count);
    const long long n = integer(1, "the node count", 0, max_count);
    long long done = 0;
    std::vector<long long> tags;
    for (long long b = 0; b < blocks; ++b) {
      const std::string block = "node block " + std::to_string(b);
      next_in("Nodes", "the header of " + block + " ('entityDim entityTag parametric numNodesInBlock')");
      expect_tokens(4, "'entityDim entityTag parametric numNodesInBlock' for " + block);
      const long long dim = integer(0, "the entity dimension of " + block, 0, 3);
      const long long parametric = integer(2, "the parametric flag of " + block, 0, 1);
      const long long count = integer(3, "the node count of " + block, 0, n - done);
      tags.clear();
      for (long long k = 0; k < count; ++k) {
        next_in("Nodes", "the tag of node " + std::to_string(k) + " of " + block);
        if (tokens_.size() != 1) {
          fail("expected one node tag per line in " + block + ", found " + std::to_string(tokens_.size()) +
               " values");
        }
        tags.push_back(integer(0, "the node tag", 1, max_count));
      }
      const std::size_t values = 3 + static_cast<std::size_t>(parametric ? dim : 0);
      for (long long k = 0; k < count; ++k) {
        const std::string what = "the coordinates of node " + std::to_string(tags[static_cast<std::size_t>(k)]);
        next_in("Nodes", what);
        if (tokens_.size() != values) {
          fail("expected " + std::to_string(values) + " numbers for " + what + ", found " +
               std::to_string(tokens_.size()));
        }
        add_node(tags[static_cast<std::size_t>(k)], tokens_.data());
      }
      done += count;
    }
    if (done != n) {
      fail("the node blocks hold " + std::to_string(done) + " nodes, the $Nodes header says " + std::to_string(n));
    }
  }

  void add_tet(long long element, const std::string_view* tags) {
    TaggedTet tet{};
    for (int c = 0; c < 4; ++c) {
      tet.tags[c] = integer_at(path_, lines_.number(), tags[c],
                               "a node of tetrahedron " + std::to_string(tets_.size()), 1, max_count);
    }
    tet.element = element;
    tet.line = lines_.number();
    tets_.push_back(tet);
  }

  void elements_v2() {
    next_in("Elements", "the element count");
    const long long n = integer(0, "the element count", 0, max_count);
    for (long long k = 0; k < n; ++k) {
      const std::string element = "element " + std::to_string(k) + " of " + std::to_string(n);
      next_in("Elements", element + " ('tag type number-of-tags tags... nodes...')");
      expect_tokens(3, "'tag type number-of-tags ...' for " + element);
      const long long tag = integer(0, "the element tag", 1, max_count);
      const long long type = integer(1, "the type of element " + std::to_string(tag), 1, max_count);
      const auto n_tags = static_cast<std::size_t>(integer(
          2, "the tag count of element " + std::to_string(tag), 0, static_cast<long long>(tokens_.size()) - 3));
      if (type != kTetrahedron) {
        ++other_elements_;
        continue;
      }
      if (tokens_.size() != 3 + n_tags + 4) {
        fail("expected 4 nodes for tetrahedron " + std::to_string(tets_.size()) + " (element " +
             std::to_string(tag) + "), found " + std::to_string(tokens_.size() - 3 - n_tags));
      }
      add_tet(tag, &tokens_[3 + n_tags]);
    }
  }

  void elements_v4() {
    next_in("Elements", "'numEntityBlocks numElements minElementTag maxElementTag'");
    expect_tokens(4, "'numEntityBlocks numElements minElementTag maxElementTag'");
    const long long blocks = integer(0, "the block count", 0, max_count);
    const long long n = integer(1, "the element count", 0, max_count);
    long long done = 0;
    for (long long b = 0; b < blocks; ++b) {
      const std::string block = "element block " + std::to_string(b);
      next_in("Elements", "the header of " + block + " ('entityDim entityTag elementType numElementsInBlock')");
      expect_tokens(4, "'entityDim entityTag elementType numElementsInBlock' for " + block);
      integer(0, "the entity dimension of " + block, 0, 3);
      const long long type = integer(2, "the element type of " + block, 1, max_count);
      const long long count = integer(3, "the element count of " + block, 0, n - done);
      for (long long k = 0; k < count; ++k) {
        next_in("Elements", "element " + std::to_string(k) + " of " + block);
        const long long tag = integer(0, "the element tag", 1, max_count);
        if (type != kTetrahedron) {
          ++other_elements_;
          continue;
        }
        if (tokens_.size() != 5) {
          fail("expected 'tag node node node node' for tetrahedron " + std::to_string(tets_.size()) +
               " (element " + std::to_string(tag) + "), found " + std::to_string(tokens_.size()) + " values");
        }
        add_tet(tag, &tokens_[1]);
      }
      done += count;
    }
    if (done != n) {
      fail("the element blocks hold " + std::to_string(done) + " elements, the $Elements header says " +
           std::to_string(n));
    }
  }

  const std::string& path_;
  const std::string& text_;
  detail::LineCursor lines_;
  std::vector<std::string_view> tokens_;
  int version_ = 2;
  bool nodes_seen_ = false;
  bool elements_seen_ = false;
  std::vector<double> coords_;
  std::vector<long long> tag_of_;  ///< each vertex's node tag
  std::unordered_map<long long, int> index_of_;
  std::vector<TaggedTet> tets_;
  long long other_elements_ = 0;
};

}  // namespace

Shape read_msh(const std::string& path) {
  const std::string text = detail::read_file(path);
  return MshReader(path, text).read();
}

namespace detail {
namespace {

/// MSH 2.2 ASCII: nodes numbered from 1 in vertex order, each tetrahedron an element of type 4 with two tags
/// (physical group 0: none; elementary entity 1), numbered from 1.
class MshWriter : public FormatWriter {
 public:
  using FormatWriter::FormatWriter;

  void write_frame(FrameFile& file, const FrameBlock& block, int f) override {
    const FrameOutput& o = output_;
    file.buffer += "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n" + std::to_string(o.n_vertices) + "\n";
    for (int i = 0; i < o.n_vertices; ++i) {
      file.buffer += std::to_string(i + 1) + " ";
      vertex_line(file, "", block, f, i, o.dim);
    }
    const auto n_tets = static_cast<int>(o.tets.rows());
    file.buffer += "$EndNodes\n$Elements\n" + std::to_string(n_tets) + "\n";
    for (int t = 0; t < n_tets; ++t) {
      file.buffer += std::to_string(t + 1) + " 4 2 0 1";
      for (int c = 0; c < 4; ++c) file.buffer += " " + std::to_string(o.tets(t, c) + 1);
      file.buffer += '\n';
      file.flush(false);
    }
    file.buffer += "$EndElements\n";
  }
};

}  // namespace

std::unique_ptr<FormatWriter> make_msh_writer(const FrameOutput& output) { return std::make_unique<MshWriter>(output); }

}  // namespace detail
}  // namespace morphcl
