// USDA (USD text): the frame writer, a Mesh prim with one time sample of its points per frame, and the reader of
// what it writes.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "io/format_writer.hpp"
#include "io/parse.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl {
namespace detail {
namespace {

void append_float_text(std::string& out, float value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, 9);
  out.append(buffer, result.ptr);
}

void append_double_text(std::string& out, double value) {
  char buffer[40];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

/// A layer with startTimeCode/endTimeCode/timeCodesPerSecond, its up axis and its linear unit (metersPerUnit = 1: a
/// shape's units are taken as metres, as Blender's and most DCC tools' are; UsdGeom's validators ask for both), and
/// one Mesh prim: its faces (a polygon is one face of #V corners) and `point3f[] points.timeSamples = { code: [(x, y,
/// z), ...], ... }`, followed by `float3[] extent.timeSamples`, each frame's bounding box (usda_extents).
std::string usda_header(const Eigen::MatrixXi& faces, int n_vertices, bool polygon, double start_code, double end_code,
                        double fps) {
  std::string out = "#usda 1.0\n(\n    defaultPrim = \"morph\"\n    startTimeCode = ";
  append_double_text(out, start_code);
  out += "\n    endTimeCode = ";
  append_double_text(out, end_code);
  out += "\n    timeCodesPerSecond = ";
  append_double_text(out, fps);
  out += "\n    upAxis = \"Y\"\n    metersPerUnit = 1\n)\n\ndef Mesh \"morph\"\n{\n    int[] faceVertexCounts = [";
  // A 2-D polygon is one face of every vertex, in order.
  const Eigen::Index n_faces = polygon ? (n_vertices > 0 ? 1 : 0) : faces.rows();
  for (Eigen::Index t = 0; t < n_faces; ++t) {
    if (t) out += ", ";
    out += polygon ? std::to_string(n_vertices) : "3";
  }
  out += "]\n    int[] faceVertexIndices = [";
  if (polygon) {
    for (int i = 0; i < n_vertices; ++i) out += (i ? ", " : "") + std::to_string(i);
  } else {
    for (Eigen::Index t = 0; t < faces.rows(); ++t)
      for (int c = 0; c < 3; ++c) out += (t || c ? ", " : "") + std::to_string(faces(t, c));
  }
  out += "]\n    uniform token subdivisionScheme = \"none\"\n    point3f[] points.timeSamples = {\n";
  return out;
}

void append_usda_frame(std::string& out, const FrameBlock& block, int f, double time_code) {
  out += "        ";
  append_double_text(out, time_code);
  out += ": [";
  for (int i = 0; i < block.n_vertices; ++i) {
    out += i ? ", (" : "(";
    for (int c = 0; c < 3; ++c) {
      if (c) out += ", ";
      append_float_text(out, c < block.dim ? static_cast<float>(block.at(f, i, c)) : 0.0f);
    }
    out += ')';
  }
  out += "],\n";
}

/// Appends frame f's extent sample, `code: [(lo), (hi)],`: the bounds of its points as point3f holds them.
void append_usda_extent(std::string& out, const FrameBlock& block, int f, double time_code) {
  float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (int i = 0; i < block.n_vertices; ++i)
    for (int c = 0; c < 3; ++c) {
      const float v = c < block.dim ? static_cast<float>(block.at(f, i, c)) : 0.0f;
      lo[c] = i ? std::min(lo[c], v) : v;
      hi[c] = i ? std::max(hi[c], v) : v;
    }
  out += "        ";
  append_double_text(out, time_code);
  out += ": [(";
  for (int c = 0; c < 3; ++c) {
    if (c) out += ", ";
    append_float_text(out, lo[c]);
  }
  out += "), (";
  for (int c = 0; c < 3; ++c) {
    if (c) out += ", ";
    append_float_text(out, hi[c]);
  }
  out += ")],\n";
}

/// Closes points.timeSamples, writes the extent samples (collected while the points were written) and closes the prim.
std::string usda_footer(const std::string& extents) {
  return "    }\n    float3[] extent.timeSamples = {\n" + extents + "    }\n}\n";
}

class UsdaWriter : public FormatWriter {
 public:
  using FormatWriter::FormatWriter;

  void start(OutFile& file, bool) override {
    const FrameOutput& o = output_;
    const int first = o.n_frames > 0 ? o.global(0) : 0;
    file.write(usda_header(o.faces, o.n_vertices, o.dim == 2, first + 1,
                           o.n_frames > 0 ? o.global(o.n_frames - 1) + 1 : 1, o.spec.fps));
  }

  void append(OutFile& file, const FrameBlock& block) override {
    std::string bytes;
    for (int f = 0; f < block.n_frames; ++f) {
      const int frame = output_.global(block.first_frame + f);
      bytes.clear();
      append_usda_frame(bytes, block, f, frame + 1);
      file.write(bytes);
      append_usda_extent(extents_, block, f, frame + 1);
    }
  }

  void finish(OutFile& file) override { file.write(usda_footer(extents_)); }

 private:
  std::string extents_;  ///< 2 points a frame, written after the points
};

}  // namespace

std::unique_ptr<FormatWriter> make_usda_writer(const FrameOutput& output) {
  return std::make_unique<UsdaWriter>(output);
}

}  // namespace detail

namespace {

/// A cursor over our USDA text: the few constructs that usda_header and append_usda_frame write, with line numbers.
class UsdaCursor {
 public:
  UsdaCursor(const std::string& path, const std::string& text) : path_(path), text_(text) {}

  [[noreturn]] void fail(const std::string& what) const {
    long line = 1 + static_cast<long>(std::count(text_.begin(), text_.begin() + static_cast<long>(at_), '\n'));
    throw Error(Exit::data, path_ + ":" + std::to_string(line) + ": " + what);
  }

  void skip_space() {
    while (at_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[at_]))) ++at_;
  }
  bool at_end() {
    skip_space();
    return at_ >= text_.size();
  }
  bool peek(char c) {
    skip_space();
    return at_ < text_.size() && text_[at_] == c;
  }
  void expect(char c, const std::string& context) {
    if (!peek(c)) fail("expected '" + std::string(1, c) + "' " + context + ", found " + found());
    ++at_;
  }
  /// Moves past the next occurrence of `text`; false (nothing moved) when there is none.
  bool find(const std::string& what) {
    const std::size_t p = text_.find(what, at_);
    if (p == std::string::npos) return false;
    at_ = p + what.size();
    return true;
  }
  std::size_t position() const { return at_; }
  void seek(std::size_t at) { at_ = at; }

  double number(const std::string& what) {
    skip_space();
    double value = 0.0;
    const char* begin = text_.data() + at_;
    const auto result = std::from_chars(begin, text_.data() + text_.size(), value);
    if (result.ec != std::errc() || !std::isfinite(value))
      fail("expected " + what + " (a finite number), found " + found());
    at_ += static_cast<std::size_t>(result.ptr - begin);
    return value;
  }
  long long integer(const std::string& what) {
    skip_space();
    long long value = 0;
    const char* begin = text_.data() + at_;
    const auto result = std::from_chars(begin, text_.data() + text_.size(), value);
    if (result.ec != std::errc()) fail("expected " + what + " (an integer), found " + found());
    at_ += static_cast<std::size_t>(result.ptr - begin);
    return value;
  }
  std::vector<long long> integer_list(const std::string& what) {
    std::vector<long long> values;
    expect('[', "to open " + what);
    while (!peek(']')) {
      if (!values.empty()) expect(',', "between the values of " + what);
      values.push_back(integer(what));
    }
    ++at_;
    return values;
  }

 private:
  std::string found() const {
    if (at_ >= text_.size()) return "the end of the file";
    std::string token = text_.substr(at_, std::min<std::size_t>(16, text_.size() - at_));
    token = token.substr(0, token.find('\n'));
    return "'" + token + "'";
  }

  const std::string& path_;
  const std::string& text_;
  std::size_t at_ = 0;
};

}  // namespace

FrameData read_usda(const std::string& path) {
  const std::string text = detail::read_file(path);
  UsdaCursor in(path, text);
  if (text.rfind("#usda 1.0", 0) != 0) in.fail("expected the first line '#usda 1.0'");
  FrameData out;
  const std::size_t start = in.position();
  if (in.find("timeCodesPerSecond")) {
    in.expect('=', "after timeCodesPerSecond");
    out.rate = in.number("timeCodesPerSecond");
  }
  in.seek(start);
  if (!in.find("faceVertexCounts")) in.fail("expected 'int[] faceVertexCounts = [...]'");
  in.expect('=', "after faceVertexCounts");
  const std::vector<long long> counts = in.integer_list("faceVertexCounts");
  if (!in.find("faceVertexIndices")) in.fail("expected 'int[] faceVertexIndices = [...]' after faceVertexCounts");
  in.expect('=', "after faceVertexIndices");
  const std::size_t indices_at = in.position();
  const std::vector<long long> indices = in.integer_list("faceVertexIndices");
  long long corners = 0;
  for (const long long c : counts) {
    if (c < 3) in.fail("a face of " + std::to_string(c) + " corners in faceVertexCounts, expected at least 3");
    if (c > static_cast<long long>(indices.size()) - corners)
      in.fail("faceVertexCounts adds up to more than the " + std::to_string(indices.size()) +
              " corners of faceVertexIndices");
    corners += c;
  }
  if (corners != static_cast<long long>(indices.size()))
    in.fail("faceVertexCounts adds up to " + std::to_string(corners) + " corners, but faceVertexIndices has " +
            std::to_string(indices.size()));
  if (!in.find("points.timeSamples")) in.fail("expected 'point3f[] points.timeSamples = { ... }'");
  in.expect('=', "after points.timeSamples");
  in.expect('{', "to open points.timeSamples");
  while (!in.peek('}')) {
    out.times.push_back(in.number("a time code"));
    if (out.times.size() > 1 && !(out.times.back() > out.times[out.times.size() - 2]))
      in.fail("time code " + std::to_string(out.times.back()) + " does not follow the one before in increasing order");
    in.expect(':', "after the time code");
    in.expect('[', "to open the points of a time sample");
    int n = 0;
    while (!in.peek(']')) {
      if (n) in.expect(',', "between points");
      in.expect('(', "to open a point");
      for (int c = 0; c < 3; ++c) {
        if (c) in.expect(',', "between a point's coordinates");
        // point3f: the text is read as the float it stands for.
        const std::string what = std::string("coordinate ") + "xyz"[c] + " of point " + std::to_string(n);
        const auto value = static_cast<float>(in.number(what));
        if (!std::isfinite(value)) in.fail(what + " is beyond the float range of point3f");
        out.positions.push_back(static_cast<double>(value));
      }
      in.expect(')', "to close a point");
      ++n;
    }
    in.expect(']', "to close the points of a time sample");
    if (out.times.size() == 1) {
      out.n_vertices = n;
    } else if (n != out.n_vertices) {
      in.fail("a time sample of " + std::to_string(n) + " points, expected " + std::to_string(out.n_vertices) +
              " as in the first");
    }
    if (!in.peek('}')) in.expect(',', "between time samples");
  }
  in.expect('}', "to close points.timeSamples");
  out.n_frames = static_cast<int>(out.times.size());
  for (const long long i : indices) {
    if (i < 0 || i >= out.n_vertices) {
      in.seek(indices_at);
      in.fail("a face index " + std::to_string(i) + " in faceVertexIndices, expected one in [0, " +
              std::to_string(out.n_vertices) + ")");
    }
  }
  const bool triangles = std::all_of(counts.begin(), counts.end(), [](long long c) { return c == 3; });
  out.faces.resize(triangles ? static_cast<Eigen::Index>(counts.size()) : 0, 3);
  if (triangles)
    for (Eigen::Index t = 0; t < out.faces.rows(); ++t)
      for (int c = 0; c < 3; ++c) out.faces(t, c) = static_cast<int>(indices[static_cast<std::size_t>(t * 3 + c)]);
  return out;
}

}  // namespace morphcl
