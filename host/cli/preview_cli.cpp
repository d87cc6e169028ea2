// The command line's previews: 2-D polygons with cairo, meshes through the library.
#include "cli/preview_cli.hpp"

#include <cairo.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <system_error>

#include "morphcl/error.hpp"
#include "morphcl/io/io.hpp"
#include "morphcl/io/preview.hpp"

namespace morphcl {
namespace {

void write_polygon_preview(const std::string& path, const std::vector<int>& frame_indices,
                           const std::vector<Eigen::MatrixXd>& frames) {
  const PreviewOptions options;
  const int n = static_cast<int>(frames.size());
  if (n == 0) throw Error(Exit::usage, "a preview needs at least one frame");
  const int columns = std::min(options.columns, n), rows = (n + columns - 1) / columns;
  const double tile = options.tile, margin = 0.06 * tile;

  // One view for every frame, so the frames compare; +y up.
  Eigen::Array2d lo = Eigen::Array2d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& f : frames) {
    lo = lo.min(f.colwise().minCoeff().transpose().array());
    hi = hi.max(f.colwise().maxCoeff().transpose().array());
  }
  const Eigen::Array2d extent = (hi - lo).max(1e-300);
  const double scale = std::min((tile - 2 * margin) / extent(0), (tile - 2 * margin) / extent(1));
  const Eigen::Array2d mid = 0.5 * (lo + hi);

  cairo_surface_t* surface =
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, columns * options.tile, rows * options.tile);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 11);
  for (int k = 0; k < n; ++k) {
    const double left = (k % columns) * tile, top = (k / columns) * tile;
    const auto& poly = frames[static_cast<std::size_t>(k)];
    auto x = [&](double px) { return left + 0.5 * tile + (px - mid(0)) * scale; };
    auto y = [&](double py) { return top + 0.5 * tile - (py - mid(1)) * scale; };
    cairo_move_to(cr, x(poly(0, 0)), y(poly(0, 1)));
    for (Eigen::Index i = 1; i < poly.rows(); ++i) cairo_line_to(cr, x(poly(i, 0)), y(poly(i, 1)));
    cairo_close_path(cr);
    cairo_set_source_rgb(cr, 0.80, 0.87, 0.96);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.15, 0.30, 0.60);
    cairo_set_line_width(cr, 1.4);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.16, 0.16, 0.16);
    cairo_move_to(cr, left + 4, top + 13);
    cairo_show_text(cr, std::to_string(frame_indices[static_cast<std::size_t>(k)] + 1).c_str());
    cairo_set_source_rgb(cr, 0.78, 0.78, 0.78);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, left + 0.5, top + 0.5, tile - 1, tile - 1);
    cairo_stroke(cr);
  }
  cairo_destroy(cr);

  const auto parent = std::filesystem::path(path).parent_path();
  std::error_code error;
  if (!parent.empty()) std::filesystem::create_directories(parent, error);
  if (error) {
    cairo_surface_destroy(surface);
    throw Error(Exit::cant_create, "cannot create the folder " + parent.string() + " of " + path + ": " + error.message());
  }
  std::string part;
  try {
    part = create_temporary(path);  // says why when the folder is not writable
  } catch (...) {
    cairo_surface_destroy(surface);
    throw;
  }
  const cairo_status_t status = cairo_surface_write_to_png(surface, part.c_str());
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS) {
    std::remove(part.c_str());
    throw Error(Exit::cant_create, "cannot write " + part + ": " + cairo_status_to_string(status));
  }
  std::filesystem::rename(part, path, error);
  if (error) {
    std::remove(part.c_str());
    throw Error(Exit::cant_create, "cannot rename " + part + " to " + path + ": " + error.message());
  }
}

}  // namespace

void write_cli_preview(const std::string& path, const Shape& topology, const std::vector<int>& frame_indices,
                       const std::vector<Eigen::MatrixXd>& frames) {
  if (topology.is_polygon())
    write_polygon_preview(path, frame_indices, frames);
  else
    write_preview(path, topology, frame_indices, frames);
}

}  // namespace morphcl
