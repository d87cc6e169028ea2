// SVG: the frame writer of 2-D polygons, one standalone SVG 1.1 document per frame (there is no SVG reader).
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "io/format_writer.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl::detail {
namespace {

/// One axis of an SVG viewBox: [min, min + size] holds [lo - margin, hi + margin], with min + size computed in
/// double (as a reader does) never short of hi + margin.
struct ViewSpan {
  double min = 0.0;
  double size = 0.0;
};

ViewSpan view_span(double lo, double hi, double margin) {
  ViewSpan span;
  span.min = lo - margin;
  const double top = hi + margin;
  span.size = top - span.min;
  for (int step = 0; step < 64 && span.min + span.size < top; ++step) {
    span.size = std::nextafter(span.size, std::numeric_limits<double>::infinity());
  }
  return span;
}

/// The start of a standalone SVG 1.1 document that shows the frame whose vertices lie in [x0, x1] by [y0, y1]:
/// a viewBox with a margin of 5% of the larger side, +y up (the polygon is drawn in a group that flips y), and
/// the polygon element up to its points attribute's opening quote.
std::string svg_start(double x0, double x1, double y0, double y1) {
  double extent = std::max(x1 - x0, y1 - y0);
  if (!(extent > 0.0)) extent = std::max({std::abs(x0), std::abs(x1), std::abs(y0), std::abs(y1)});  // one point
  if (!(extent > 0.0) || !std::isfinite(extent)) extent = 1.0;
  const ViewSpan x = view_span(x0, x1, 0.05 * extent);
  const ViewSpan y = view_span(-y1, -y0, 0.05 * extent);  // the flipped y of the vertices
  const double longest = std::max(x.size, y.size);
  const auto pixels = [&](double size) {
    const double px = 512.0 * size / longest;
    return std::to_string(std::isfinite(px) ? std::max(1L, std::lround(px)) : 512L);
  };

  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"no\"?>\n"
                    "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" +
                    pixels(x.size) + "\" height=\"" + pixels(y.size) + "\" viewBox=\"";
  const double box[4] = {x.min, y.min, x.size, y.size};
  for (int k = 0; k < 4; ++k) {
    if (k) out += ' ';
    append_shortest(out, box[k]);
  }
  out += "\">\n<g transform=\"scale(1,-1)\">\n<polygon fill=\"none\" stroke=\"black\" stroke-width=\"";
  append_shortest(out, 0.005 * extent);
  out += "\" stroke-linejoin=\"round\" points=\"";
  return out;
}

class SvgWriter : public FormatWriter {
 public:
  using FormatWriter::FormatWriter;

  void write_frame(FrameFile& file, const FrameBlock& block, int f) override {
    const Precision precision = block.precision();
    double x0 = 0.0, x1 = 0.0, y0 = 0.0, y1 = 0.0;
    for (int i = 0; i < output_.n_vertices; ++i) {
      const double x = block.at(f, i, 0);
      const double y = block.at(f, i, 1);
      x0 = i ? std::min(x0, x) : x;
      x1 = i ? std::max(x1, x) : x;
      y0 = i ? std::min(y0, y) : y;
      y1 = i ? std::max(y1, y) : y;
    }
    file.buffer += svg_start(x0, x1, y0, y1);
    for (int i = 0; i < output_.n_vertices; ++i) {
      if (i) file.buffer += ' ';
      append_number(file.buffer, block.at(f, i, 0), precision);
      file.buffer += ',';
      append_number(file.buffer, block.at(f, i, 1), precision);
      file.flush(false);
    }
    file.buffer += "\"/>\n</g>\n</svg>\n";
  }
};

}  // namespace

std::unique_ptr<FormatWriter> make_svg_writer(const FrameOutput& output) { return std::make_unique<SvgWriter>(output); }

}  // namespace morphcl::detail
