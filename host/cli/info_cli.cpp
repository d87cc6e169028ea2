// `morphcl info`: shapes, their topology and defects, correspondence, and what a run will need.
#include "cli/info_cli.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>

#include "morphcl/methods/info.hpp"
#include "morphcl/io/io.hpp"
#include "morphcl/parallel_rows.hpp"

namespace morphcl {
namespace {

std::string bytes_text(std::uint64_t bytes) {
  char text[64];
  if (bytes < 1024)
    std::snprintf(text, sizeof text, "%llu B", static_cast<unsigned long long>(bytes));
  else if (bytes < (1ull << 20))
    std::snprintf(text, sizeof text, "%.1f KiB", static_cast<double>(bytes) / 1024);
  else if (bytes < (1ull << 30))
    std::snprintf(text, sizeof text, "%.1f MiB", static_cast<double>(bytes) / (1 << 20));
  else
    std::snprintf(text, sizeof text, "%.2f GiB", static_cast<double>(bytes) / (1 << 30));
  return text;
}

// Up to five items of a list, then "...".
template <class T, class F>
std::string first_items(const std::vector<T>& items, F&& show) {
  std::string text;
  for (std::size_t k = 0; k < items.size() && k < 5; ++k) text += (k ? ", " : "") + show(items[k]);
  if (items.size() > 5) text += ", ...";
  return text;
}

void print_text(std::FILE* out, const std::vector<ShapeInfo>& infos, const std::vector<std::string>& differences,
                const RunEstimate& run, std::size_t n_shapes) {
  for (const ShapeInfo& s : infos) {
    if (s.skeleton)
      std::fprintf(out, "%s: %d-D skeleton, %d vertices, %d segments (%d distinct)\n", s.source.c_str(), s.dim,
                   s.n_vertices, s.n_segments, s.n_edges);
    else if (s.tet_mesh)
      std::fprintf(out, "%s: tetrahedral mesh, %d vertices, %d tetrahedra, %d edges, %d boundary triangles\n",
                   s.source.c_str(), s.n_vertices, s.n_tets, s.n_edges, s.n_boundary_faces);
    else
      std::fprintf(out, "%s: %s, %d vertices, %d faces, %d edges\n", s.source.c_str(),
                   s.dim == 2 ? "2-D polygon" : "3-D mesh", s.n_vertices, s.n_faces, s.n_edges);
    if (s.lo.size() > 0) {
      std::string box, size;
      for (Eigen::Index c = 0; c < s.lo.size(); ++c) {
        char part[96];
        std::snprintf(part, sizeof part, "%s[%.6g, %.6g]", c ? " x " : "", s.lo(c), s.hi(c));
        box += part;
        std::snprintf(part, sizeof part, "%s%.6g", c ? " x " : "", s.hi(c) - s.lo(c));
        size += part;
      }
      std::fprintf(out, "  bounding box: %s (size %s)\n", box.c_str(), size.c_str());
    }
    std::fprintf(out, "  connected components: %d", s.components);
    if (s.isolated_vertices > 0) std::fprintf(out, " (%d isolated vertices)", s.isolated_vertices);
    if (s.skeleton) {
      std::fprintf(out, "\n  end vertices: %d, branch vertices: %d", s.end_vertices, s.branch_vertices);
      std::fprintf(out, "\n  zero-length segments: %zu", s.degenerate_segments.size());
      if (!s.degenerate_segments.empty())
        std::fprintf(out, " (%s)", first_items(s.degenerate_segments, [](int e) { return std::to_string(e); }).c_str());
      std::fprintf(out, "\n  duplicate segments: %zu", s.duplicate_segments.size());
      if (!s.duplicate_segments.empty())
        std::fprintf(out, " (%s)", first_items(s.duplicate_segments, [](const std::pair<int, int>& p) {
                                     return std::to_string(p.second) + " repeats " + std::to_string(p.first);
                                   }).c_str());
      std::fprintf(out, "\n");
      continue;
    }
    if (s.tet_mesh) {
      const auto list = [](const std::vector<int>& items) {
        return items.empty() ? std::string() : " (" + first_items(items, [](int t) { return std::to_string(t); }) + ")";
      };
      std::fprintf(out, "\n  volume: %.6g", s.volume);
      std::fprintf(out, "\n  inverted tetrahedra: %zu%s", s.inverted_tets.size(), list(s.inverted_tets).c_str());
      std::fprintf(out, "\n  degenerate tetrahedra: %zu%s", s.degenerate_tets.size(), list(s.degenerate_tets).c_str());
      std::fprintf(out, "\n  duplicate tetrahedra: %zu", s.duplicate_tets.size());
      if (!s.duplicate_tets.empty())
        std::fprintf(out, " (%s)", first_items(s.duplicate_tets, [](const std::pair<int, int>& p) {
                                     return std::to_string(p.second) + " repeats " + std::to_string(p.first);
                                   }).c_str());
      std::fprintf(out, "\n");
      continue;
    }
    std::fprintf(out, "\n  boundary loops: %zu", s.boundary_loops.size());
    if (!s.boundary_loops.empty())
      std::fprintf(out, " (edges: %s)", first_items(s.boundary_loops, [](int n) { return std::to_string(n); }).c_str());
    std::fprintf(out, "\n  %s: %zu", s.dim == 2 ? "zero-length edges" : "degenerate faces", s.degenerate_faces.size());
    if (!s.degenerate_faces.empty())
      std::fprintf(out, " (%s)", first_items(s.degenerate_faces, [](int f) { return std::to_string(f); }).c_str());
    if (s.dim == 2) {  // a polygon has no faces to repeat and no edges to share
      std::fprintf(out, "\n");
      continue;
    }
    std::fprintf(out, "\n  duplicate faces: %zu", s.duplicate_faces.size());
    if (!s.duplicate_faces.empty())
      std::fprintf(out, " (%s)", first_items(s.duplicate_faces, [](const std::pair<int, int>& p) {
                                   return std::to_string(p.second) + " repeats " + std::to_string(p.first);
                                 }).c_str());
    std::fprintf(out, "\n  non-manifold edges: %zu", s.non_manifold_edges.size());
    if (!s.non_manifold_edges.empty())
      std::fprintf(out, " (%s)", first_items(s.non_manifold_edges, [](const std::pair<int, int>& p) {
                                   return std::to_string(p.first) + "-" + std::to_string(p.second);
                                 }).c_str());
    std::fprintf(out, "\n");
  }
  if (n_shapes > 1) {
    if (differences.empty())
      std::fprintf(out, "the %zu shapes correspond\n", n_shapes);
    else {
      std::fprintf(out, "the shapes do not correspond:\n");
      for (const auto& d : differences) std::fprintf(out, "  %s\n", d.c_str());
    }
  }
  std::fprintf(out, "a run of %d frames:\n  output files (float):", run.n_frames);
  for (std::size_t k = 0; k < run.output_bytes.size(); ++k) {
    const auto& [format, bytes] = run.output_bytes[k];
    const bool bound = format == "obj" || format == "off" || format == "txt" || format == "vtu" || format == "msh" ||
                       format == "glb";
    // glTF's lengths are 32 bits: the writer refuses a larger file before the run.
    const bool refused = format == "glb" && bytes > std::numeric_limits<std::uint32_t>::max();
    std::fprintf(out, "%s %s %s%s%s", k ? "," : "", format.c_str(), bound ? "<= " : "", bytes_text(bytes).c_str(),
                 refused ? " (over glTF's 4 GiB: refused)" : "");
  }
  std::fprintf(out, "\n");
  for (const auto& d : run.device)
    std::fprintf(out, "  device memory (%s): blocks of %d frames, %s of frames + %s of inputs per block\n",
                 d.precision.c_str(), d.block_frames, bytes_text(d.block_bytes).c_str(),
                 bytes_text(d.input_bytes).c_str());
}

nlohmann::json to_json(const ShapeInfo& s) {
  nlohmann::json j;
  j["source"] = s.source;
  j["dim"] = s.dim;
  j["vertices"] = s.n_vertices;
  j["faces"] = s.n_faces;
  j["edges"] = s.n_edges;
  j["bounding_box"] = {{"min", std::vector<double>(s.lo.data(), s.lo.data() + s.lo.size())},
                       {"max", std::vector<double>(s.hi.data(), s.hi.data() + s.hi.size())}};
  j["components"] = s.components;
  j["isolated_vertices"] = s.isolated_vertices;
  j["boundary_loops"] = s.boundary_loops;
  j["degenerate_faces"] = s.degenerate_faces;
  j["duplicate_faces"] = nlohmann::json::array();
  for (const auto& [a, b] : s.duplicate_faces) j["duplicate_faces"].push_back({a, b});
  j["non_manifold_edges"] = nlohmann::json::array();
  for (const auto& [a, b] : s.non_manifold_edges) j["non_manifold_edges"].push_back({a, b});
  j["kind"] = s.skeleton ? "skeleton" : s.tet_mesh ? "tetrahedral mesh" : s.dim == 2 ? "polygon" : "mesh";
  if (s.tet_mesh) {
    j["tetrahedra"] = s.n_tets;
    j["boundary_faces"] = s.n_boundary_faces;
    j["volume"] = s.volume;
    j["inverted_tetrahedra"] = s.inverted_tets;
    j["degenerate_tetrahedra"] = s.degenerate_tets;
    j["duplicate_tetrahedra"] = nlohmann::json::array();
    for (const auto& [a, b] : s.duplicate_tets) j["duplicate_tetrahedra"].push_back({a, b});
  }
  if (s.skeleton) {
    j["segments"] = s.n_segments;
    j["end_vertices"] = s.end_vertices;
    j["branch_vertices"] = s.branch_vertices;
    j["degenerate_segments"] = s.degenerate_segments;
    j["duplicate_segments"] = nlohmann::json::array();
    for (const auto& [a, b] : s.duplicate_segments) j["duplicate_segments"].push_back({a, b});
  }
  return j;
}

}  // namespace

int run_info(const std::vector<std::string>& inputs, int n_frames, bool json, std::FILE* out) {
  const std::vector<Shape> shapes = read_shapes(inputs, host_threads());
  std::vector<ShapeInfo> infos;
  for (const auto& s : shapes) infos.push_back(analyze_shape(s));
  const auto differences = correspondence_differences(shapes);
  const RunEstimate run = estimate_run(shapes[0], std::max<int>(2, static_cast<int>(shapes.size())), n_frames);
  if (!json) {
    print_text(out, infos, differences, run, shapes.size());
    return 0;
  }
  nlohmann::json j;
  j["shapes"] = nlohmann::json::array();
  for (const auto& s : infos) j["shapes"].push_back(to_json(s));
  j["correspond"] = differences.empty();
  j["differences"] = differences;
  nlohmann::json r;
  r["frames"] = run.n_frames;
  r["output_bytes"] = nlohmann::json::object();
  for (const auto& [format, bytes] : run.output_bytes) r["output_bytes"][format] = bytes;
  r["device"] = nlohmann::json::array();
  for (const auto& d : run.device)
    r["device"].push_back({{"precision", d.precision},
                           {"block_frames", d.block_frames},
                           {"block_bytes", d.block_bytes},
                           {"input_bytes", d.input_bytes}});
  j["run"] = r;
  std::fprintf(out, "%s\n", j.dump(2).c_str());
  return 0;
}

}  // namespace morphcl
