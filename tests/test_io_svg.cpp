// SVG frames: points round-trip exactly, the fitted viewBox, stroke widths, names, and meshes refused.
#include "test_io_support.hpp"

namespace {

/// The value of attribute `name` of the first `<tag ...>` element of an XML document.
std::string xml_attribute(const std::string& xml, const std::string& tag, const std::string& name) {
  const std::size_t start = xml.find("<" + tag + " ");
  INFO("<" << tag << " " << name << "=...>");
  REQUIRE(start != std::string::npos);
  const std::string element = xml.substr(start, xml.find('>', start) - start);
  const std::size_t at = element.find(" " + name + "=\"");
  REQUIRE(at != std::string::npos);
  const std::size_t value = at + name.size() + 3;
  const std::size_t close = element.find('"', value);
  REQUIRE(close != std::string::npos);
  return element.substr(value, close - value);
}

std::size_t count_of(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

/// A whole token as a T (from_chars, so a float is read as a float, not rounded twice).
template <typename T>
T parse_number(std::string_view token) {
  T value{};
  const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
  INFO("the number '" << token << "'");
  REQUIRE(result.ec == std::errc());
  REQUIRE(result.ptr == token.data() + token.size());
  return value;
}

/// What an SVG frame file says: its viewBox, pixel size, stroke width and the polygon's points.
template <typename T>
struct SvgFrame {
  std::array<double, 4> view_box{};  ///< min-x, min-y, width, height
  double width = 0.0;
  double height = 0.0;
  double stroke_width = 0.0;
  std::vector<std::array<T, 2>> points;
};

/// Reads one of our SVG frames, checking that it is a standalone SVG 1.1 document with one unfilled polygon drawn
/// in a group that flips y.
template <typename T>
SvgFrame<T> read_svg(const std::string& path) {
  INFO("SVG file " << path);
  const std::string svg = read_bytes(path);
  const std::string declaration = "<?xml version=\"1.0\" ";
  REQUIRE(svg.compare(0, declaration.size(), declaration) == 0);
  REQUIRE(xml_attribute(svg, "svg", "xmlns") == "http://www.w3.org/2000/svg");
  REQUIRE(xml_attribute(svg, "svg", "version") == "1.1");
  REQUIRE(xml_attribute(svg, "g", "transform") == "scale(1,-1)");
  REQUIRE(count_of(svg, "<polygon ") == 1);
  REQUIRE(count_of(svg, "<") == 6);  // <?xml, <svg, <g, <polygon, </g>, </svg>
  REQUIRE(xml_attribute(svg, "polygon", "fill") == "none");
  REQUIRE(!xml_attribute(svg, "polygon", "stroke").empty());
  REQUIRE(svg.size() >= 7);
  REQUIRE(svg.compare(svg.size() - 7, 7, "</svg>\n") == 0);

  SvgFrame<T> frame;
  std::istringstream box(xml_attribute(svg, "svg", "viewBox"));
  for (double& value : frame.view_box) {
    std::string token;
    REQUIRE(box >> token);
    value = parse_number<double>(token);
  }
  std::string rest;
  REQUIRE_FALSE(box >> rest);
  frame.width = parse_number<double>(xml_attribute(svg, "svg", "width"));
  frame.height = parse_number<double>(xml_attribute(svg, "svg", "height"));
  frame.stroke_width = parse_number<double>(xml_attribute(svg, "polygon", "stroke-width"));
  std::istringstream points(xml_attribute(svg, "polygon", "points"));
  for (std::string token; points >> token;) {
    const std::size_t comma = token.find(',');
    INFO("the point '" << token << "'");
    REQUIRE(comma != std::string::npos);
    const std::string_view pair = token;
    frame.points.push_back({parse_number<T>(pair.substr(0, comma)), parse_number<T>(pair.substr(comma + 1))});
  }
  return frame;
}

/// The viewBox holds every point (y flipped, in double as a renderer computes it), with a margin of about 5% of
/// the larger side of the points' bounding box when that is not empty, and the stroke stays inside the margin.
template <typename T>
void require_fitted_view_box(const SvgFrame<T>& frame) {
  const auto& [min_x, min_y, width, height] = frame.view_box;
  INFO("viewBox " << min_x << ' ' << min_y << ' ' << width << ' ' << height);
  REQUIRE(std::isfinite(min_x));
  REQUIRE(std::isfinite(min_y));
  REQUIRE(width > 0.0);
  REQUIRE(height > 0.0);
  REQUIRE(!frame.points.empty());
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto& point : frame.points) {
    const double x = static_cast<double>(point[0]);
    const double y = -static_cast<double>(point[1]);  // the group flips y
    INFO("point " << x << ", " << -y);
    REQUIRE(min_x <= x);
    REQUIRE(x <= min_x + width);
    REQUIRE(min_y <= y);
    REQUIRE(y <= min_y + height);
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  }
  const double extent = std::max(x1 - x0, y1 - y0);
  REQUIRE(frame.stroke_width > 0.0);
  if (extent > 0.0) {
    const double margin = 0.05 * extent;
    const double slack = 1e-6 * extent + 4 * std::numeric_limits<double>::epsilon() *
                                              std::max({std::abs(x0), std::abs(x1), std::abs(y0), std::abs(y1)});
    CHECK(std::abs((x0 - min_x) - margin) <= slack);
    CHECK(std::abs((min_x + width - x1) - margin) <= slack);
    CHECK(std::abs((y0 - min_y) - margin) <= slack);
    CHECK(std::abs((min_y + height - y1) - margin) <= slack);
    CHECK(frame.stroke_width < margin);
  }
  REQUIRE(frame.width >= 1.0);
  REQUIRE(frame.height >= 1.0);
  const double pixels_per_unit = std::max(frame.width, frame.height) / std::max(width, height);
  CHECK(std::abs(frame.width - width * pixels_per_unit) <= 0.5 + 1e-9);  // the viewBox's aspect, to the pixel
  CHECK(std::abs(frame.height - height * pixels_per_unit) <= 0.5 + 1e-9);
}

/// xmllint finds the file well-formed; without xmllint the test case is skipped (the rest of it still runs).
void check_well_formed(const std::vector<std::string>& paths) {
  if (std::system("xmllint --version > /dev/null 2>&1") != 0) {
    morphcl_test::skip("xmllint not found (Debian: libxml2-utils): the SVG files are not checked with an XML parser");
    return;
  }
  for (const std::string& path : paths) {
    INFO("xmllint --noout " << path);
    CHECK(std::system(("xmllint --noout '" + path + "' > /dev/null 2>&1").c_str()) == 0);
  }
}

template <typename T>
void check_svg_round_trip(const Shape& polygon) {
  TempDir dir;
  constexpr int n_frames = 5;
  const std::vector<T> values = moving_frames<T>(polygon, n_frames);
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("out"), "svg", "s", polygon, n_frames);
  REQUIRE(spec.format == FrameFormat::svg);
  std::vector<std::string> paths;
  {
    morphcl::FrameWriter writer(spec, polygon, n_frames);
    write_in_blocks(writer, values, polygon, n_frames, 2);
    paths = writer.finish();
  }
  REQUIRE(paths.size() == static_cast<std::size_t>(n_frames));
  REQUIRE(no_part_files(dir));
  REQUIRE(dir.list().size() == static_cast<std::size_t>(n_frames));
  for (int f = 0; f < n_frames; ++f) {
    const std::string& path = paths[static_cast<std::size_t>(f)];
    INFO("frame " << f << " in " << path);
    REQUIRE(path == (dir.path() / "out" / ("s.000" + std::to_string(f + 1) + ".svg")).string());
    const SvgFrame<T> frame = read_svg<T>(path);
    REQUIRE(frame.points.size() == static_cast<std::size_t>(polygon.n_vertices()));
    for (int i = 0; i < polygon.n_vertices(); ++i) {
      for (int c = 0; c < 2; ++c) {
        const T expected = values[(static_cast<std::size_t>(f) * polygon.n_vertices() + i) * 2 + c];
        REQUIRE(frame.points[static_cast<std::size_t>(i)][static_cast<std::size_t>(c)] == expected);
      }
    }
    require_fitted_view_box(frame);
  }
  check_well_formed(paths);
}

/// The one frame of `points` (x, y pairs), written as SVG and read back.
template <typename T>
SvgFrame<T> svg_of(const std::vector<T>& points) {
  TempDir dir;
  Shape polygon;
  polygon.V.resize(static_cast<Eigen::Index>(points.size() / 2), 2);
  for (std::size_t k = 0; k < points.size(); ++k) {
    polygon.V(static_cast<Eigen::Index>(k / 2), static_cast<Eigen::Index>(k % 2)) = static_cast<double>(points[k]);
  }
  polygon.F.resize(0, 3);
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("one.svg"), "", "", polygon, 1);
  morphcl::FrameWriter writer(spec, polygon, 1);
  write_in_blocks(writer, points, polygon, 1, 1);
  const std::vector<std::string> paths = writer.finish();
  REQUIRE(paths == std::vector<std::string>{dir.file("one.0001.svg")});
  SvgFrame<T> frame = read_svg<T>(paths[0]);
  REQUIRE(frame.points.size() * 2 == points.size());
  for (std::size_t k = 0; k < points.size(); ++k) REQUIRE(frame.points[k / 2][k % 2] == points[k]);
  check_well_formed(paths);
  return frame;
}

template <typename T>
void check_awkward_view_boxes() {
  const std::vector<std::vector<double>> cases{
      {1e6, -1e6, 1e6 + 1e-3, -1e6, 1e6 + 1e-3, -1e6 + 2e-3},  // far from the origin, small
      {1e-30, 0, 3e-30, 1e-30, -2e-30, 2e-30},                  // tiny
      {-3e30, 1e30, 2e30, -1e30, 0, 4e30},                      // huge
      {0, 0, 1, 0, 2.5, 0},                                     // no height
      {5, 0, 5, 1, 5, -3},                                      // no width
      {3, 4, 3, 4, 3, 4},                                       // one point
      {0, 0, 0, 0, 0, 0},                                       // the origin only
      {-0.1, 0.7, 0.2, 0.3, 1.0 / 3, -2.0 / 3, 0.1, 0.1},       // digits that do not end
      {-1.51, 0, 4.49, 0, 0, 1},                                // min + (max - min) rounds below max
  };
  for (const std::vector<double>& points : cases) {
    std::vector<T> typed;
    for (const double value : points) typed.push_back(static_cast<T>(value));
    INFO("points " << Catch::Detail::stringify(points));
    require_fitted_view_box(svg_of(typed));
  }
}

}  // namespace

TEST_CASE("svg: frames round-trip their points exactly, in float and double", "[io]") {
  check_svg_round_trip<float>(test_polygon());
  check_svg_round_trip<double>(test_polygon());
}

TEST_CASE("svg: the viewBox holds every point with a 5% margin, even for degenerate frames", "[io]") {
  check_awkward_view_boxes<float>();
  check_awkward_view_boxes<double>();
}

TEST_CASE("svg: the stroke width follows the frame's size", "[io]") {
  const std::vector<double> small{0, 0, 2, 0, 2.5, 1, 1, 2, -0.5, 1};
  std::vector<double> large;
  for (const double value : small) large.push_back(value * 1000.0 + 7.0);
  const SvgFrame<double> a = svg_of(small);
  const SvgFrame<double> b = svg_of(large);
  CHECK(b.stroke_width == Approx(a.stroke_width * 1000.0).epsilon(1e-12));
  CHECK(b.view_box[2] == Approx(a.view_box[2] * 1000.0).epsilon(1e-12));
  CHECK(b.view_box[3] == Approx(a.view_box[3] * 1000.0).epsilon(1e-12));
}

TEST_CASE("svg: output names follow the other sequence formats", "[io]") {
  TempDir dir;
  const Shape polygon = test_polygon();
  const auto spec = [&](const std::string& output, const std::string& format, int n_frames = 3) {
    return morphcl::make_output_spec(output, format, "shape", polygon, n_frames);
  };
  CHECK(spec("name.svg", "").format == FrameFormat::svg);
  CHECK(morphcl::frame_path(spec("name.svg", ""), 0) == "name.0001.svg");
  CHECK(morphcl::frame_path(spec("name.svg", "svg"), 2) == "name.0003.svg");
  CHECK(morphcl::frame_path(spec("a/NAME.SVG", "Svg"), 0) == "a/NAME.0001.SVG");
  CHECK(morphcl::frame_path(spec("m.svg", "", 10000), 9999) == "m.10000.svg");
  CHECK(spec("f.%02d.svg", "").format == FrameFormat::svg);
  CHECK(morphcl::frame_path(spec("f.%02d.svg", ""), 0) == "f.01.svg");
  CHECK(morphcl::frame_path(spec("f_%d.svg", "svg"), 11) == "f_12.svg");
  const morphcl::OutputSpec in_dir = spec(dir.file("frames"), "svg");
  CHECK(in_dir.format == FrameFormat::svg);
  CHECK(fs::is_directory(dir.file("frames")));
  CHECK(morphcl::frame_path(in_dir, 0) == (dir.path() / "frames" / "shape.0001.svg").string());
  CHECK(spec(dir.file("frames"), "").format == FrameFormat::polygon);  // txt stays the polygons' default

  CHECK(morphcl::parse_frame_format("svg") == FrameFormat::svg);
  CHECK(morphcl::parse_frame_format("SVG") == FrameFormat::svg);
  CHECK(std::string(morphcl::extension_of(FrameFormat::svg)) == "svg");
  CHECK(morphcl::frame_format_from_path("a/b.npy/frame.Svg", FrameFormat::obj) == FrameFormat::svg);
  CHECK(morphcl::frame_format_from_path("a/b.svg/frame", FrameFormat::polygon) == FrameFormat::polygon);

  REQUIRE_ERROR(spec("x.svg", "txt"), Exit::usage, "x.svg", "svg", "txt");
  REQUIRE_ERROR(spec("x.txt", "svg"), Exit::usage, "x.txt", "svg", "txt");
  REQUIRE_ERROR(spec("f.%d.svg", "npy"), Exit::usage, "svg", "npy");
  REQUIRE_ERROR(spec("f.%d.%d.svg", ""), Exit::usage, "bad output pattern");
}

TEST_CASE("svg: a mesh cannot be written as SVG", "[io]") {
  TempDir dir;
  const Shape mesh = Mesh().shape("pyramid.obj");
  REQUIRE_ERROR(morphcl::make_output_spec("x.svg", "", "s", mesh, 2), Exit::usage, "pyramid.obj", "mesh", "svg");
  REQUIRE_ERROR(morphcl::make_output_spec("x.%d.svg", "", "s", mesh, 2), Exit::usage, "mesh", "svg");
  REQUIRE_ERROR(morphcl::make_output_spec(dir.file("d"), "svg", "s", mesh, 2), Exit::usage, "mesh", "svg");
  CHECK_FALSE(fs::exists(dir.file("d")));
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("p.svg"), "", "s", test_polygon(), 2);
  REQUIRE_ERROR(morphcl::FrameWriter(spec, mesh, 2), Exit::usage, "pyramid.obj", "mesh", "svg");
  REQUIRE_ERROR(morphcl::make_output_spec("x.obj", "", "s", test_polygon(), 2), Exit::usage, "polygon", "svg");
  REQUIRE(dir.list().empty());
}

TEST_CASE("svg: frame files are final as soon as they are written", "[io]") {
  TempDir dir;
  const Shape polygon = test_polygon();
  const std::vector<float> values = moving_frames<float>(polygon, 3);
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("f.svg"), "", "", polygon, 3);
  REQUIRE(spec.format == FrameFormat::svg);
  SECTION("finish returns the complete files") {
    morphcl::FrameWriter writer(spec, polygon, 3);
    write_in_blocks(writer, values, polygon, 3, 1);
    REQUIRE(dir.list() == std::vector<std::string>{".f.%04d.svg.lock", "f.0001.svg", "f.0002.svg", "f.0003.svg"});
    const std::vector<std::string> paths = writer.finish();
    REQUIRE(paths == std::vector<std::string>{dir.file("f.0001.svg"), dir.file("f.0002.svg"), dir.file("f.0003.svg")});
    REQUIRE(dir.list() == std::vector<std::string>{"f.0001.svg", "f.0002.svg", "f.0003.svg"});
    REQUIRE(writer.finish() == paths);
  }
  SECTION("a writer destroyed without finish keeps the complete frames and its claim goes") {
    {
      morphcl::FrameWriter writer(spec, polygon, 3);
      write_in_blocks(writer, values, polygon, 3, 2, 2);
      REQUIRE(dir.list().size() == 3);  // two frames and the claim
    }
    REQUIRE(dir.list() == std::vector<std::string>{"f.0001.svg", "f.0002.svg"});
  }
  SECTION("missing frames: the complete frames are kept, no .part is left") {
    morphcl::FrameWriter writer(spec, polygon, 3);
    write_in_blocks(writer, values, polygon, 3, 1, 2);
    REQUIRE_ERROR(writer.finish(), Exit::io, "2 of 3 frames");
    REQUIRE(dir.list() == std::vector<std::string>{"f.0001.svg", "f.0002.svg"});
    CHECK(read_svg<float>(dir.file("f.0002.svg")).points.size() == static_cast<std::size_t>(polygon.n_vertices()));
  }
  SECTION("a missing folder is a cant_create error for the claim") {
    const std::string missing = dir.file("missing");
    const morphcl::OutputSpec in_missing = morphcl::make_output_spec(missing + "/f.%02d.svg", "", "", polygon, 3);
    REQUIRE_ERROR(morphcl::FrameWriter(in_missing, polygon, 3), Exit::cant_create,
                  "cannot create the lock file " + missing + "/.f.%02d.svg.lock");
    REQUIRE(dir.list().empty());
  }
}
