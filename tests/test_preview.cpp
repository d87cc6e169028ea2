// The preview rasterizer: coverage, shared edges, depth order, a cube seen from a face, and golden contact sheets.
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <random>

#include "morphcl/frames.hpp"
#include "morphcl/methods/affine_frames.hpp"
#include "morphcl/methods/blend.hpp"
#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/io/preview.hpp"
#include "test_util.hpp"

using namespace morphcl;
using morphcl_test::skip;
using morphcl_test::test_seed;
namespace fs = std::filesystem;

namespace {

std::vector<double> empty_depth(const Image& image) {
  return std::vector<double>(static_cast<std::size_t>(image.width) * image.height,
                             std::numeric_limits<double>::infinity());
}

long count_color(const Image& image, Rgb c) {
  long n = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const std::uint8_t* p = image.at(x, y);
      n += p[0] == c.r && p[1] == c.g && p[2] == c.b;
    }
  return n;
}

// The area of the triangle S (3 by >= 2, rows x y) inside the rectangle [0, w] by [0, h].
double clipped_area(const Eigen::MatrixXd& S, double w, double h) {
  std::vector<Eigen::Vector2d> poly = {S.row(0).head<2>().transpose(), S.row(1).head<2>().transpose(),
                                       S.row(2).head<2>().transpose()};
  // Each side as (axis, bound, keep below): x >= 0, x <= w, y >= 0, y <= h.
  const struct {
    int axis;
    double bound;
    bool below;
  } sides[] = {{0, 0, false}, {0, w, true}, {1, 0, false}, {1, h, true}};
  for (const auto& side : sides) {
    auto in = [&](const Eigen::Vector2d& p) {
      return side.below ? p(side.axis) <= side.bound : p(side.axis) >= side.bound;
    };
    std::vector<Eigen::Vector2d> out;
    for (std::size_t k = 0; k < poly.size(); ++k) {
      const Eigen::Vector2d a = poly[k], b = poly[(k + 1) % poly.size()];
      if (in(a)) out.push_back(a);
      if (in(a) != in(b)) {
        const double t = (side.bound - a(side.axis)) / (b(side.axis) - a(side.axis));
        out.push_back(a + t * (b - a));
      }
    }
    poly = out;
    if (poly.empty()) return 0;
  }
  double twice = 0;
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const Eigen::Vector2d a = poly[k], b = poly[(k + 1) % poly.size()];
    twice += a(0) * b(1) - a(1) * b(0);
  }
  return std::abs(twice) / 2;
}

long count_not_white(const Image& image) {
  long n = 0;
  for (std::size_t k = 0; k < image.rgb.size(); k += 3)
    n += !(image.rgb[k] == 255 && image.rgb[k + 1] == 255 && image.rgb[k + 2] == 255);
  return n;
}

// An axis-aligned cube [-1, 1]^3: 8 vertices, 12 triangles, counter-clockwise from outside.
Shape cube() {
  Shape s;
  s.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) s.V.row(i) << (i & 1 ? 1 : -1), (i & 2 ? 1 : -1), (i & 4 ? 1 : -1);
  s.F.resize(12, 3);
  s.F << 0, 2, 1, 1, 2, 3,  // z = -1
      4, 5, 6, 5, 7, 6,     // z = +1
      0, 1, 4, 1, 5, 4,     // y = -1
      2, 6, 3, 3, 6, 7,     // y = +1
      0, 4, 2, 2, 4, 6,     // x = -1
      1, 3, 5, 3, 7, 5;     // x = +1
  s.source = "<cube>";
  return s;
}

// Frames [0, n) of the reference blend of a and b, each #V by 3.
std::vector<Eigen::MatrixXd> blend_frames(const Shape& a, const Shape& b, const std::vector<int>& indices, int n) {
  BlendProblem p;
  p.shapes = {a.V, b.V};
  p.weights = two_shape_weights(n);
  const auto values = blend_reference(p, 0, n);
  std::vector<Eigen::MatrixXd> frames;
  for (const int f : indices) {
    Eigen::MatrixXd m(a.n_vertices(), 3);
    for (int i = 0; i < a.n_vertices(); ++i)
      for (int c = 0; c < 3; ++c) m(i, c) = values[(static_cast<std::size_t>(f) * a.n_vertices() + i) * 3 + c];
    frames.push_back(m);
  }
  return frames;
}

// Compares `image` pixel by pixel with tests/data/golden/<name>; MORPHCL_UPDATE_GOLDEN=1 rewrites the golden instead,
// and then the test case is skipped: it compared nothing.
void check_golden(const Image& image, const std::string& name) {
  const std::string golden = std::string(MORPHCL_TEST_DATA) + "/golden/" + name;
  const char* update = std::getenv("MORPHCL_UPDATE_GOLDEN");
  if (update && std::string(update) == "1") {
    write_png(golden, image);
    skip("MORPHCL_UPDATE_GOLDEN=1: rewrote " + golden + ", compared nothing");
    return;
  }
  const std::string actual = (fs::temp_directory_path() / ("morphcl-actual-" + name)).string();
  const std::string hint = " (after an intended change: MORPHCL_UPDATE_GOLDEN=1 morphcl_tests_host \"[golden]\")";
  if (!fs::exists(golden)) {
    write_png(actual, image);
    FAIL(golden << " is missing; this run's image is " << actual << hint);
  }
  const Image expected = read_png(golden);
  long differ = 0;
  int first_x = -1, first_y = -1;
  if (expected.width == image.width && expected.height == image.height) {
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x)
        if (!std::equal(image.at(x, y), image.at(x, y) + 3, expected.at(x, y)) && differ++ == 0) {
          first_x = x;
          first_y = y;
        }
  }
  if (expected.width != image.width || expected.height != image.height || differ > 0) {
    write_png(actual, image);
    FAIL(name << ": the rendering differs from " << golden << ": " << image.width << "x" << image.height << " vs "
              << expected.width << "x" << expected.height << ", " << differ << " pixels differ (first at " << first_x
              << ", " << first_y << "); this run's image is " << actual << hint);
  }
}

}  // namespace

TEST_CASE("preview: a triangle covers its area in pixels", "[preview]") {
  const unsigned seed = test_seed(71);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-20.0, 220.0);  // some corners outside the 200 by 200 image
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::MatrixXd S(3, 3);
    for (int i = 0; i < 3; ++i) S.row(i) << u(rng), u(rng), 1.0;
    Eigen::MatrixXi F(1, 3);
    F << 0, 1, 2;
    Image image(200, 200);
    auto depth = empty_depth(image);
    rasterize_triangles(S, F, {Rgb{10, 20, 30}}, image, depth);
    // The exact area of the triangle clipped to the image (Sutherland-Hodgman against the four sides, then the
    // shoelace formula); pixel coverage differs from it by at most about the boundary length.
    const double inside = clipped_area(S, 200, 200);
    const double perimeter = (S.row(0) - S.row(1)).head<2>().norm() + (S.row(1) - S.row(2)).head<2>().norm() +
                             (S.row(2) - S.row(0)).head<2>().norm();
    const double tolerance = perimeter + 4;
    INFO("trial " << trial << ": area " << inside << ", perimeter " << perimeter);
    CHECK(std::abs(static_cast<double>(count_color(image, {10, 20, 30})) - inside) <= tolerance);
  }
}

TEST_CASE("preview: a triangle far larger than the image covers all of it", "[preview]") {
  Eigen::MatrixXd S(3, 3);
  S << -1e9, -1e9, 0.5, 3e9, -1e9, 0.5, -1e9, 3e9, 0.5;
  Eigen::MatrixXi F(1, 3);
  F << 0, 1, 2;
  Image image(200, 100);
  auto depth = empty_depth(image);
  rasterize_triangles(S, F, {Rgb{1, 2, 3}}, image, depth);
  CHECK(count_color(image, {1, 2, 3}) == 200 * 100);
}

TEST_CASE("preview: triangles sharing edges cover each pixel exactly once", "[preview]") {
  const unsigned seed = test_seed(72);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  // A fan of 7 triangles around a centre, corners on a circle: a convex heptagon, with edges through pixel centres
  // sometimes (the centre sits on one).
  const int n = 7;
  Eigen::MatrixXd S(n + 1, 3);
  S.row(0) << 64.5, 64.5, 0.0;
  for (int k = 0; k < n; ++k) {
    const double a = 2 * kPi * k / n + jitter(rng);
    S.row(k + 1) << 64.5 + 50 * std::cos(a), 64.5 + 50 * std::sin(a), 0.0;
  }
  std::vector<int> owner(128 * 128, 0);
  for (int k = 0; k < n; ++k) {
    Eigen::MatrixXi F(1, 3);
    F << 0, k + 1, (k + 1) % n + 1;
    Image image(128, 128);
    auto depth = empty_depth(image);
    rasterize_triangles(S, F, {Rgb{0, 0, 0}}, image, depth);
    for (int y = 0; y < 128; ++y)
      for (int x = 0; x < 128; ++x) owner[static_cast<std::size_t>(y) * 128 + x] += image.at(x, y)[0] == 0;
  }
  long twice = 0, holes = 0;
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 128; ++x) {
      const int count = owner[static_cast<std::size_t>(y) * 128 + x];
      twice += count > 1;
      // Pixels well inside the heptagon (its inscribed radius is at least 50 cos(pi/7 + 0.3) > 35) must be covered.
      const double r = std::hypot(x + 0.5 - 64.5, y + 0.5 - 64.5);
      holes += r < 34 && count == 0;
    }
  CHECK(twice == 0);
  CHECK(holes == 0);
}

TEST_CASE("preview: the nearer of two overlapping triangles is drawn, in either order", "[preview]") {
  Eigen::MatrixXd S(6, 3);
  S << 10, 10, 2.0, 90, 20, 2.0, 30, 90, 2.0,  // far
      20, 5, 1.0, 95, 60, 1.0, 5, 70, 1.0;     // near
  const Rgb far{200, 0, 0}, near{0, 0, 200};
  for (const bool near_first : {false, true}) {
    Eigen::MatrixXi F(2, 3);
    std::vector<Rgb> colors;
    if (near_first) {
      F << 3, 4, 5, 0, 1, 2;
      colors = {near, far};
    } else {
      F << 0, 1, 2, 3, 4, 5;
      colors = {far, near};
    }
    Image image(100, 100);
    auto depth = empty_depth(image);
    rasterize_triangles(S, F, colors, image, depth);
    INFO("near triangle drawn " << (near_first ? "first" : "second"));
    // (40, 40) is inside both; the near triangle alone covers the same pixels whatever the order.
    const std::uint8_t* p = image.at(40, 40);
    CHECK((p[0] == near.r && p[2] == near.b));
    Image alone(100, 100);
    auto alone_depth = empty_depth(alone);
    Eigen::MatrixXi G(1, 3);
    G << 3, 4, 5;
    rasterize_triangles(S, G, {near}, alone, alone_depth);
    CHECK(count_color(image, near) == count_color(alone, near));
    CHECK(count_color(image, far) > 0);
  }
}

TEST_CASE("preview: a cube seen from a face is one evenly lit square", "[preview]") {
  const Shape c = cube();
  Camera camera;
  camera.rotation.setIdentity();  // looking along -z: the z = +1 face towards the viewer
  camera.center.setZero();
  camera.scale = 50;  // the face spans pixels [14, 114) of a 128 image
  camera.width = camera.height = 128;
  const Image image = render_mesh(c.F, c.V, camera);
  CHECK(count_not_white(image) == 100 * 100);
  const std::uint8_t* centre = image.at(64, 64);
  const Rgb face{centre[0], centre[1], centre[2]};
  CHECK(count_color(image, face) == 100 * 100);
  CHECK(image.at(13, 64)[0] == 255);
  CHECK(image.at(114, 64)[0] == 255);
  CHECK(image.at(14, 14)[0] != 255);
  CHECK(image.at(113, 113)[0] != 255);
}

TEST_CASE("preview: the fitted camera keeps every frame inside its margins", "[preview]") {
  const Shape sphere = icosphere(2);
  const Shape far = bumpy_copy(sphere, 2.0);
  std::vector<Eigen::MatrixXd> frames = {sphere.V, far.V};
  frames[1].col(0).array() += 3.0;  // one frame moved away: the camera must hold both
  const Camera camera = fit_camera(frames, 120, 80);
  for (const auto& V : frames) {
    const Eigen::MatrixXd S = camera.project(V);
    CHECK(S.col(0).minCoeff() >= 0.06 * 120 - 1e-9);
    CHECK(S.col(0).maxCoeff() <= 0.94 * 120 + 1e-9);
    CHECK(S.col(1).minCoeff() >= 0.06 * 80 - 1e-9);
    CHECK(S.col(1).maxCoeff() <= 0.94 * 80 + 1e-9);
  }
}

TEST_CASE("preview: chosen frames are evenly spaced and include the first and the last", "[preview]") {
  for (const int n : {1, 2, 3, 7, 17, 24, 100, 100003}) {
    for (const int k : {1, 2, 3, 8, 17}) {
      INFO(n << " frames, " << k << " chosen");
      const auto idx = preview_frame_indices(n, k);
      REQUIRE(static_cast<int>(idx.size()) == std::min(n, k));
      CHECK(idx.front() == 0);
      if (k > 1) CHECK(idx.back() == n - 1);
      int lo = n, hi = 0;
      for (std::size_t j = 1; j < idx.size(); ++j) {
        CHECK(idx[j] > idx[j - 1]);
        lo = std::min(lo, idx[j] - idx[j - 1]);
        hi = std::max(hi, idx[j] - idx[j - 1]);
      }
      if (idx.size() > 1) CHECK(hi - lo <= 1);
    }
  }
  morphcl_test::require_error([] { preview_frame_indices(0, 8); }, Exit::usage, {"frame"});
}

TEST_CASE("preview: the capture keeps exactly the chosen frames of blocks of any size", "[preview]") {
  const int n_frames = 17, n_vertices = 7, dim = 3;
  std::vector<float> values(static_cast<std::size_t>(n_frames) * n_vertices * dim);
  for (std::size_t k = 0; k < values.size(); ++k) values[k] = static_cast<float>(k) * 0.5f;
  for (const int block : {1, 3, 5, 17}) {
    INFO("blocks of " << block);
    PreviewCapture capture(preview_frame_indices(n_frames, 4));
    for (int first = 0; first < n_frames; first += block) {
      CHECK(!capture.complete());
      FrameBlock b;
      b.first_frame = first;
      b.n_frames = std::min(block, n_frames - first);
      b.n_vertices = n_vertices;
      b.dim = dim;
      b.f32 = values.data() + static_cast<std::size_t>(first) * n_vertices * dim;
      capture(b);
    }
    REQUIRE(capture.complete());
    for (std::size_t j = 0; j < capture.indices().size(); ++j) {
      const int f = capture.indices()[j];
      const Eigen::MatrixXd& m = capture.frames()[j];
      REQUIRE(m.rows() == n_vertices);
      for (int i = 0; i < n_vertices; ++i)
        for (int c = 0; c < dim; ++c)
          CHECK(m(i, c) == values[(static_cast<std::size_t>(f) * n_vertices + i) * dim + c]);
    }
  }
}

TEST_CASE("preview: PNG files read back pixel for pixel", "[preview][io]") {
  const unsigned seed = test_seed(73);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  Image image(7, 93);
  for (auto& v : image.rgb) v = static_cast<std::uint8_t>(rng() & 0xff);
  const fs::path dir = fs::temp_directory_path() / ("morphcl-png-" + std::to_string(seed));
  const std::string path = (dir / "sub" / "x.png").string();
  write_png(path, image);
  CHECK(!fs::exists(path + ".part"));
  const Image back = read_png(path);
  CHECK(back.width == 7);
  CHECK(back.height == 93);
  CHECK(back.rgb == image.rgb);
  fs::remove_all(dir);
  morphcl_test::require_error([&] { read_png(path); }, Exit::no_input, {path});
}

TEST_CASE("preview: a polygon topology is refused by the library's preview", "[preview]") {
  const Shape arm = bent_arm(1.0, 5);
  morphcl_test::require_error([&] { write_preview("x.png", arm, {0}, {arm.V}); }, Exit::usage, {"2-D"});
}

TEST_CASE("preview: skeletons are drawn as their segments, 2-D from above and 3-D in the meshes' view",
          "[preview][skeleton]") {
  // One segment across a 2-D frame, from (0, 0) to (1, 0), and an isolated far vertex that fixes the view: the
  // camera fits (0, -1) .. (1, 1), so the segment is the middle row of the tile from 6% to 47% of the width...
  Eigen::MatrixXi E(1, 2);
  E << 0, 1;
  Eigen::MatrixXd V(4, 2);
  V << 0, 0, 1, 0, 0, 1, 0, -1;
  PreviewOptions options;
  options.tile = 100;
  options.labels = false;
  const Image sheet = skeleton_contact_sheet(E, {V}, {}, options);
  REQUIRE(sheet.width == 100);
  REQUIRE(sheet.height == 100);
  const auto inked = [&](int x, int y) { return sheet.at(x, y)[0] < 128; };
  // The tile spans 88 pixels for the 2 units of height: x = 28 + 44 u, y = 50.
  for (int x = 30; x <= 70; x += 5) {
    INFO("x " << x);
    CHECK(inked(x, 50));
    CHECK(!inked(x, 40));  // well off the capsule (radius 1, joints 1.6)
  }
  CHECK(!inked(90, 50));  // past the segment's end
  CHECK(!inked(28, 10));  // at the far vertex, which is in no segment: no joint drawn
  // The same shape as 3-D frames (z = 0) is drawn too, in the meshes' view: ink, but elsewhere.
  Eigen::MatrixXd V3 = Eigen::MatrixXd::Zero(4, 3);
  V3.leftCols(2) = V;
  const Image sheet3 = skeleton_contact_sheet(E, {V3, V3}, {"1", "2"}, options);
  CHECK(sheet3.width == 200);
  std::size_t ink = 0;
  for (const std::uint8_t v : sheet3.rgb) ink += v < 128;
  CHECK(ink > 2 * 3 * 60);  // two tiles of a segment at least 60 pixels long, all three channels dark
  // Through write_preview, with the labels.
  Shape skeleton;
  skeleton.V = V3;
  skeleton.E = E;
  const auto path = (std::filesystem::temp_directory_path() / "morphcl-test-skeleton-preview.png").string();
  write_preview(path, skeleton, {0, 4}, {V3, V3});
  const Image back = read_png(path);
  CHECK(back.width == 2 * PreviewOptions{}.tile);
  std::filesystem::remove(path);
  CHECK_THROWS_WITH(skeleton_contact_sheet(E, {}, {}, options), Catch::Contains("at least one frame"));
  CHECK_THROWS_WITH(skeleton_contact_sheet(E, {Eigen::MatrixXd::Zero(4, 1)}, {}, options),
                    Catch::Contains("#V by 2 or #V by 3"));
}

TEST_CASE("preview: contact sheets match the golden images", "[preview][golden]") {
  const Shape sphere = icosphere(3);
  SECTION("linear blend, sphere to bumpy copy, 4 frames of 9") {
    const auto idx = preview_frame_indices(9, 4);
    const auto frames = blend_frames(sphere, bumpy_copy(sphere, 0.6), idx, 9);
    std::vector<std::string> labels;
    for (const int f : idx) labels.push_back(std::to_string(f + 1));
    PreviewOptions options;
    options.tile = 128;
    options.columns = 2;
    const Image sheet = mesh_contact_sheet(sphere.F, frames, labels, options);
    CHECK(sheet.width == 256);
    CHECK(sheet.height == 256);
    check_golden(sheet, "linear-sphere-bumpy.png");
  }
  SECTION("affine, a bumpy copy turned by 150 degrees, 3 frames") {
    const Shape turned = bumpy_copy(sphere, 150.0 * kPi / 180.0);
    const AffinePlan plan = make_affine_plan(sphere.V, turned.V, AffineOptions{});
    const auto values = affine_frames_reference(plan, sphere.V, frame_times(3));
    std::vector<Eigen::MatrixXd> frames;
    for (int f = 0; f < 3; ++f) {
      Eigen::MatrixXd m(sphere.n_vertices(), 3);
      for (int i = 0; i < sphere.n_vertices(); ++i)
        for (int c = 0; c < 3; ++c) m(i, c) = values[(static_cast<std::size_t>(f) * sphere.n_vertices() + i) * 3 + c];
      frames.push_back(m);
    }
    PreviewOptions options;
    options.tile = 96;
    const Image sheet = mesh_contact_sheet(sphere.F, frames, {"t=0", "t=.5", "t=1"}, options);
    CHECK(sheet.width == 288);
    CHECK(sheet.height == 96);
    check_golden(sheet, "affine-turned.png");
  }
}
