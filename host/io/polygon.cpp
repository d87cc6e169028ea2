// Text polygons (.txt, .xy): the shape reader (one "x y" per line) and the frame writer, which writes the same.
#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "io/format_writer.hpp"
#include "io/parse.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl {

using detail::fail_at;
using detail::fail_in;
using detail::LineCursor;
using detail::make_shape;
using detail::max_count;
using detail::next_tokens;
using detail::number_at;
using detail::read_file;

Shape read_polygon(const std::string& path) {
  const std::string text = read_file(path);
  LineCursor lines(text);
  std::vector<std::string_view> tokens;
  std::vector<double> coords;
  while (next_tokens(lines, tokens)) {
    const std::string what = "vertex " + std::to_string(coords.size() / 2);
    if (tokens.size() != 2) {
      fail_at(path, lines.number(),
              "expected 2 numbers (x y) for " + what + ", found " + std::to_string(tokens.size()));
    }
    for (const std::string_view token : tokens) coords.push_back(number_at(path, lines.number(), token, what));
    if (coords.size() / 2 > static_cast<std::size_t>(max_count)) fail_in(path, "too many vertices");
  }
  if (coords.empty()) detail::fail_no_vertices(path, text, "expected lines of 'x y'");
  if (coords.size() < 6) {
    fail_in(path, "a polygon needs at least 3 vertices, found " + std::to_string(coords.size() / 2));
  }
  return make_shape(path, coords, 2, {});
}

namespace detail {
namespace {

class PolygonWriter : public FormatWriter {
 public:
  using FormatWriter::FormatWriter;

  void write_frame(FrameFile& file, const FrameBlock& block, int f) override {
    for (int i = 0; i < output_.n_vertices; ++i) vertex_line(file, "", block, f, i, output_.dim);
  }
};

}  // namespace

std::unique_ptr<FormatWriter> make_polygon_writer(const FrameOutput& output) {
  return std::make_unique<PolygonWriter>(output);
}

}  // namespace detail
}  // namespace morphcl
