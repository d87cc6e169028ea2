// Tetrahedral meshes and open polylines through the command line: as-rigid-as-possible, differential and linear
// frames of .msh inputs on the device against the library's reference, vtu sequences that keep the tetrahedra,
// info, previews, the refusals; intrinsic frames of open polylines (--open and planar OBJ chains).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/io/io.hpp"
#include "morphcl/methods/arap.hpp"
#include "morphcl/methods/blend.hpp"
#include "morphcl/methods/intrinsic.hpp"
#include "test_cli_util.hpp"
#include "test_util.hpp"

using namespace morphcl_test;

namespace {

// A Gmsh ASCII 2.2 file of a tetrahedral mesh, written here independently of the library's writer.
void write_msh(const fs::path& path, const morphcl::Shape& shape) {
  std::ofstream out(path);
  out.precision(17);
  out << "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n" << shape.n_vertices() << '\n';
  for (int i = 0; i < shape.n_vertices(); ++i)
    out << i + 1 << ' ' << shape.V(i, 0) << ' ' << shape.V(i, 1) << ' ' << shape.V(i, 2) << '\n';
  out << "$EndNodes\n$Elements\n" << shape.n_tets() << '\n';
  for (int t = 0; t < shape.n_tets(); ++t)
    out << t + 1 << " 4 2 0 1 " << shape.T(t, 0) + 1 << ' ' << shape.T(t, 1) + 1 << ' ' << shape.T(t, 2) + 1 << ' '
        << shape.T(t, 3) + 1 << '\n';
  out << "$EndElements\n";
}

void write_points(const fs::path& path, const Eigen::MatrixXd& V) {
  std::ofstream out(path);
  out.precision(17);
  for (Eigen::Index i = 0; i < V.rows(); ++i) out << V(i, 0) << ' ' << V(i, 1) << '\n';
}

}  // namespace

TEST_CASE("cli volume: arap, differential and linear frames of tetrahedral meshes match the library's reference",
          "[cli][tet]") {
  const fs::path dir = fresh_dir("cli-volume");
  const morphcl::Shape a = morphcl::twisting_bar(0, 8, 2, 2), b = morphcl::twisting_bar(2.5, 8, 2, 2);
  write_msh(dir / "a.msh", a);
  write_msh(dir / "b.msh", b);
  const std::string pair = q(dir / "a.msh") + " " + q(dir / "b.msh");
  const morphcl::Shape ra = morphcl::read_shape((dir / "a.msh").string()), rb = morphcl::read_shape((dir / "b.msh").string());
  REQUIRE(ra.n_tets() == a.n_tets());
  {
    // A wave along the bar for the differential method: vertex i starts at 0.6 x_i / 6.
    std::ofstream onset(dir / "onset.txt");
    for (int i = 0; i < a.n_vertices(); ++i) onset << 0.1 * a.V(i, 0) << '\n';
  }
  for (const int n_frames : {1, 3, 17}) {
    INFO(n_frames << " frames");
    const morphcl::ArapPlan plan = morphcl::make_arap_plan(ra, rb);
    const auto reference = morphcl::arap_frames_reference(plan, morphcl::frame_times(n_frames));
    const Run arap = run("arap " + pair + " -n " + std::to_string(n_frames) + " -o " + q(dir / "arap.npy"));
    INFO(arap.output);
    REQUIRE(arap.code == 0);
    CHECK(arap.output.find("tetrahedra in 3-D") != std::string::npos);
    const morphcl::FrameData frames = morphcl::read_frames((dir / "arap.npy").string());
    REQUIRE(frames.n_frames == n_frames);
    // Float solves to 1e-5, as in the library's device test (tests/test_tet_device.cpp).
    CHECK(max_relative_difference(frames.positions, reference) <= 5e-4);

    const Run linear = run("linear " + pair + " -n " + std::to_string(n_frames) + " -q -o " + q(dir / "linear"));
    REQUIRE(linear.code == 0);
    // A folder gets the tetrahedral mesh's default sequence, .vtu files that keep the tetrahedra.
    const std::vector<std::string> names = names_in(dir / "linear");
    REQUIRE(names.size() == static_cast<std::size_t>(n_frames));
    const morphcl::Shape last = morphcl::read_shape((dir / "linear" / names.back()).string());
    CHECK(last.T == a.T);
    const double t = morphcl::frame_times(n_frames).back();
    CHECK((last.V - ((1 - t) * ra.V + t * rb.V)).cwiseAbs().maxCoeff() <= 1e-6 * 6);

    // --check compares the device's frames with the reference's and exits 70 past the tolerance.
    const Run differential = run("differential " + pair + " -n " + std::to_string(n_frames) + " --onset " +
                                 q(dir / "onset.txt") + " --duration 0.4 -q -o " + q(dir / "d.npy") + " --check");
    INFO(differential.output);
    CHECK(differential.code == 0);
  }
  // The reference backend gives the reference's frames.
  const Run reference_run = run("arap " + pair + " -n 5 -q --device reference -o " + q(dir / "ref.npy"));
  REQUIRE(reference_run.code == 0);
  const auto reference = morphcl::arap_frames_reference(morphcl::make_arap_plan(ra, rb), morphcl::frame_times(5));
  CHECK(max_relative_difference(morphcl::read_frames((dir / "ref.npy").string()).positions, reference) <= 1e-12);
  // A preview draws the boundary surface.
  const Run preview = run("arap " + pair + " -n 5 -q -o " + q(dir / "p.npy") + " --preview " + q(dir / "p.png"));
  CHECK(preview.code == 0);
  CHECK(fs::file_size(dir / "p.png") > 1000);
}

TEST_CASE("cli volume: info describes a tetrahedral mesh, and inverted targets, normals and faces formats are refused",
          "[cli][tet]") {
  const fs::path dir = fresh_dir("cli-volume-info");
  const morphcl::Shape a = morphcl::twisting_bar(0, 4, 2, 1);
  write_msh(dir / "a.msh", a);
  const Run info = run("info " + q(dir / "a.msh"));
  INFO(info.output);
  REQUIRE(info.code == 0);
  for (const char* part : {"tetrahedral mesh, 30 vertices, 48 tetrahedra", "56 boundary triangles", "volume: 6",
                           "inverted tetrahedra: 0", "connected components: 1"})
    CHECK(info.output.find(part) != std::string::npos);
  const Run json = run("info --json " + q(dir / "a.msh"));
  CHECK(json.output.find("\"kind\": \"tetrahedral mesh\"") != std::string::npos);
  CHECK(json.output.find("\"tetrahedra\": 48") != std::string::npos);

  morphcl::Shape mirrored = a;
  mirrored.V.col(0) *= -1;
  write_msh(dir / "m.msh", mirrored);
  const Run inverted = run("arap " + q(dir / "a.msh") + " " + q(dir / "m.msh") + " -n 3 -q -o " + q(dir / "x.npy"));
  CHECK(inverted.code == 65);
  CHECK(inverted.output.find("inverted") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "x.npy"));
  const Run info_mirrored = run("info " + q(dir / "m.msh"));
  CHECK(info_mirrored.output.find("inverted tetrahedra: 48") != std::string::npos);

  const Run normals = run("linear " + q(dir / "a.msh") + " " + q(dir / "a.msh") + " -n 2 -q --normals -o " +
                          q(dir / "n.npy"));
  CHECK(normals.code == 64);
  CHECK(normals.output.find("tetrahedral mesh") != std::string::npos);
  const Run ply = run("linear " + q(dir / "a.msh") + " " + q(dir / "a.msh") + " -n 2 -q -o " + q(dir / "x.ply"));
  CHECK(ply.code == 64);
  const Run intrinsic = run("intrinsic " + q(dir / "a.msh") + " " + q(dir / "a.msh") + " -n 2 -q -o " + q(dir / "i.npy"));
  CHECK(intrinsic.code == 64);
}

TEST_CASE("cli intrinsic open: --open polylines and planar OBJ chains match the library's reference", "[cli][intrinsic]") {
  const fs::path dir = fresh_dir("cli-open");
  const unsigned seed = Catch::rngSeed() * 2654435761u + 77;
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> turn(-1.0, 1.0);
  for (const int n : {2, 7, 93}) {
    INFO(n << " vertices");
    Eigen::MatrixXd P(n, 2), Q(n, 2);
    for (Eigen::MatrixXd* V : {&P, &Q}) {
      double heading = turn(rng);
      V->row(0) << turn(rng), turn(rng);
      for (int i = 1; i < n; ++i) {
        V->row(i) = V->row(i - 1) + 0.2 * Eigen::RowVector2d(std::cos(heading), std::sin(heading));
        heading += turn(rng);
      }
    }
    write_points(dir / "p.txt", P);
    write_points(dir / "q.txt", Q);
    morphcl::IntrinsicOptions options;
    options.open = true;
    // The library's plan of the values as the files hold them (17 digits: exactly P and Q).
    const morphcl::IntrinsicPlan plan = morphcl::make_intrinsic_plan(P, Q, options);
    // (A .txt polygon has at least 3 vertices; 2 go through the OBJ chain below.)
    for (const int n_frames : {1, 3, 17}) {
      if (n < 3) break;
      const auto reference = morphcl::intrinsic_frames_reference(plan, morphcl::frame_times(n_frames));
      const Run open = run("intrinsic --open " + q(dir / "p.txt") + " " + q(dir / "q.txt") + " -n " +
                           std::to_string(n_frames) + " -q -o " + q(dir / "open.npy"));
      INFO(open.output);
      REQUIRE(open.code == 0);
      CHECK(max_relative_difference(morphcl::read_frames((dir / "open.npy").string()).positions, reference) <= 1e-5);
    }
    // Without --open the same files are closed polygons (and these random walks may well cross themselves).
    // As OBJ chains in the plane z = 0, the polylines are open without the flag; frames go to OBJ with 'l' lines.
    for (const auto& [name, V] : {std::pair<const char*, const Eigen::MatrixXd*>{"p.obj", &P}, {"q.obj", &Q}}) {
      std::ofstream out(dir / name);
      out.precision(17);
      for (int i = 0; i < n; ++i) out << "v " << (*V)(i, 0) << ' ' << (*V)(i, 1) << " 0\n";
      for (int i = 0; i + 1 < n; ++i) out << "l " << i + 1 << ' ' << i + 2 << '\n';
    }
    const Run chain = run("intrinsic " + q(dir / "p.obj") + " " + q(dir / "q.obj") + " -n 3 -q -o " + q(dir / "c.npy"));
    INFO(chain.output);
    REQUIRE(chain.code == 0);
    CHECK(max_relative_difference(morphcl::read_frames((dir / "c.npy").string()).positions,
                       morphcl::intrinsic_frames_reference(plan, morphcl::frame_times(3))) <= 1e-5);
    const Run obj = run("intrinsic " + q(dir / "p.obj") + " " + q(dir / "q.obj") + " -n 3 -q -o " + q(dir / "c.obj"));
    REQUIRE(obj.code == 0);
    const morphcl::Shape middle = morphcl::read_shape((dir / "c.0002.obj").string());
    CHECK(middle.n_segments() == n - 1);
    // The same chains as 2-D OBJ skeletons ('v x y' lines) give the same frames.
    for (const auto& [name, V] : {std::pair<const char*, const Eigen::MatrixXd*>{"p2.obj", &P}, {"q2.obj", &Q}}) {
      std::ofstream out(dir / name);
      out.precision(17);
      for (int i = 0; i < n; ++i) out << "v " << (*V)(i, 0) << ' ' << (*V)(i, 1) << '\n';
      out << 'l';
      for (int i = 0; i < n; ++i) out << ' ' << i + 1;
      out << '\n';
    }
    const Run flat = run("intrinsic " + q(dir / "p2.obj") + " " + q(dir / "q2.obj") + " -n 3 -q -o " + q(dir / "f.npy"));
    INFO(flat.output);
    REQUIRE(flat.code == 0);
    CHECK(max_relative_difference(morphcl::read_frames((dir / "f.npy").string()).positions,
                       morphcl::intrinsic_frames_reference(plan, morphcl::frame_times(3))) <= 1e-5);
  }
  // A branching skeleton is no polyline; a chain off the plane is not 2-D.
  {
    std::ofstream out(dir / "branch.obj");
    out << "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 1 1 0\nl 1 2\nl 2 3\nl 2 4\n";
  }
  const Run branch = run("intrinsic " + q(dir / "branch.obj") + " " + q(dir / "branch.obj") + " -n 2 -q -o " +
                         q(dir / "b.npy"));
  CHECK(branch.code == 64);
  CHECK(branch.output.find("one open chain") != std::string::npos);
  {
    std::ofstream out(dir / "lifted.obj");
    out << "v 0 0 0\nv 1 0 0.5\nv 2 0 0\nl 1 2 3\n";
  }
  const Run lifted = run("intrinsic " + q(dir / "lifted.obj") + " " + q(dir / "lifted.obj") + " -n 2 -q -o " +
                         q(dir / "l.npy"));
  CHECK(lifted.code == 65);
  CHECK(lifted.output.find("plane z = 0") != std::string::npos);
}
