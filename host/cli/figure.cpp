// Figure 4.4 of the chapter, drawn with cairo as SVG and PNG.
#include "cli/figure.hpp"

#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <functional>

#include "morphcl/frames.hpp"
#include "morphcl/methods/affine_frames.hpp"
#include "morphcl/methods/blend.hpp"
#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/methods/intrinsic.hpp"
#include "morphcl/error.hpp"

namespace morphcl {
namespace {

constexpr double kPanelWidth = 380, kPanelHeight = 240, kLabelHeight = 28, kMargin = 16;
constexpr int kFrames = 9, kPathSamples = 121;

struct Row {
  const char* label;
  Decomposition decomposition;
  int turns;
};

const Row kRows[] = {
    {"(a) linear vertex interpolation", Decomposition::linear, 0},
    {"(b) SVD: A = Ra D Rb, angles and scales interpolated", Decomposition::svd, 0},
    {"(c) SVD with 2 pi taken from the rotation", Decomposition::svd, -1},
    {"(d) polar: A(t) = R^t ((1 - t) I + t S), eq. 4.5", Decomposition::polar, 0},
};

// The triangle of the figure and its target: turned by 150 degrees, stretched, sheared and moved.
Eigen::MatrixXd source_triangle() {
  Eigen::MatrixXd v(3, 2);
  v << -1.0, -0.55, 1.1, -0.45, -0.1, 0.95;
  return v;
}

Eigen::MatrixXd target_triangle(const Eigen::MatrixXd& source) {
  const double a = 150.0 * kPi / 180.0;
  Eigen::Matrix2d rotation;
  rotation << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  Eigen::Matrix2d stretch;
  stretch << 1.35, 0.35, 0.0, 0.75;
  Eigen::MatrixXd target = source * (rotation * stretch).transpose();
  target.rowwise() += Eigen::RowVector2d(3.2, 0.4);
  return target;
}

std::vector<Eigen::MatrixXd> frames_of(const Row& row, const Eigen::MatrixXd& source, const Eigen::MatrixXd& target,
                                       int n) {
  AffineOptions options;
  options.decomposition = row.decomposition;
  options.turns = row.turns;
  const AffinePlan plan = make_affine_plan(source, target, options);
  const auto values = affine_frames_reference(plan, source, frame_times(n));
  std::vector<Eigen::MatrixXd> frames;
  for (int f = 0; f < n; ++f) {
    Eigen::MatrixXd frame(3, 2);
    for (int i = 0; i < 3; ++i)
      for (int c = 0; c < 2; ++c) frame(i, c) = values[(static_cast<std::size_t>(f) * 3 + i) * 2 + c];
    frames.push_back(frame);
  }
  return frames;
}

struct View {
  double scale, x0, y0, left, top;
  double x(double px) const { return left + (px - x0) * scale; }
  double y(double py) const { return top + kPanelHeight - (py - y0) * scale; }  // y up, as in the chapter
};

void draw(cairo_t* cr) {
  const Eigen::MatrixXd source = source_triangle(), target = target_triangle(source);
  std::vector<std::vector<Eigen::MatrixXd>> frames, paths;
  Eigen::Array2d lo = Eigen::Array2d::Constant(1e300), hi = Eigen::Array2d::Constant(-1e300);
  for (const Row& row : kRows) {
    frames.push_back(frames_of(row, source, target, kFrames));
    paths.push_back(frames_of(row, source, target, kPathSamples));
    for (const auto& f : paths.back()) {
      lo = lo.min(f.colwise().minCoeff().transpose().array());
      hi = hi.max(f.colwise().maxCoeff().transpose().array());
    }
  }
  // One scale for every panel, so the rows compare.
  const double pad = 0.06 * (hi - lo).maxCoeff();
  lo -= pad;
  hi += pad;
  const double scale = std::min(kPanelWidth / (hi(0) - lo(0)), kPanelHeight / (hi(1) - lo(1)));

  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 13);
  for (std::size_t r = 0; r < frames.size(); ++r) {
    const double top = kMargin + static_cast<double>(r) * (kPanelHeight + kLabelHeight + kMargin);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_move_to(cr, kMargin, top + 16);
    cairo_show_text(cr, kRows[r].label);
    for (int panel = 0; panel < 2; ++panel) {
      const View v{scale, lo(0), lo(1), kMargin + panel * (kPanelWidth + kMargin), top + kLabelHeight};
      cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
      cairo_set_line_width(cr, 1);
      cairo_rectangle(cr, v.left, v.top, kPanelWidth, kPanelHeight);
      cairo_stroke(cr);
      const std::size_t n = panel == 0 ? frames[r].size() : 2;
      for (std::size_t k = 0; k < n; ++k) {
        // Left: every frame, blue (t = 0) to red (t = 1). Right: the two ends, with the paths between them.
        const std::size_t f = panel == 0 ? k : k * (frames[r].size() - 1);
        const auto& tri = frames[r][f];
        const double t = static_cast<double>(f) / static_cast<double>(frames[r].size() - 1);
        cairo_set_source_rgba(cr, t, 0.25, 1 - t, 0.9);
        cairo_set_line_width(cr, 1.6);
        cairo_move_to(cr, v.x(tri(0, 0)), v.y(tri(0, 1)));
        for (int i = 1; i < 3; ++i) cairo_line_to(cr, v.x(tri(i, 0)), v.y(tri(i, 1)));
        cairo_close_path(cr);
        cairo_stroke(cr);
      }
      if (panel == 1) {
        cairo_set_source_rgb(cr, 0.2, 0.6, 0.2);
        cairo_set_line_width(cr, 1.2);
        for (int i = 0; i < 3; ++i) {
          cairo_move_to(cr, v.x(paths[r][0](i, 0)), v.y(paths[r][0](i, 1)));
          for (const auto& p : paths[r]) cairo_line_to(cr, v.x(p(i, 0)), v.y(p(i, 1)));
          cairo_stroke(cr);
        }
      }
    }
  }
}

constexpr double kWidth = 2 * kPanelWidth + 3 * kMargin;
constexpr double kHeight = 4 * (kPanelHeight + kLabelHeight + kMargin) + kMargin;

void check(cairo_status_t status, const std::string& path) {
  if (status != CAIRO_STATUS_SUCCESS)
    throw Error(Exit::cant_create, "cannot write " + path + ": " + cairo_status_to_string(status));
}

void commit(const std::string& part, const std::string& path) {
  std::error_code error;
  std::filesystem::rename(part, path, error);
  if (error) throw Error(Exit::cant_create, "cannot rename " + part + " to " + path + ": " + error.message());
}


// Draws with `paint` onto an SVG and a PNG surface of width by height points, each written as .part and renamed.
std::vector<std::string> write_figure(const std::string& stem, double width, double height,
                                      const std::function<void(cairo_t*)>& paint) {
  const std::string svg = stem + ".svg", png = stem + ".png";
  const auto parent = std::filesystem::path(stem).parent_path();
  std::error_code error;
  if (!parent.empty()) std::filesystem::create_directories(parent, error);
  if (error) throw Error(Exit::cant_create, "cannot create " + parent.string() + ": " + error.message());
  {
    cairo_surface_t* surface = cairo_svg_surface_create((svg + ".part").c_str(), width, height);
    cairo_t* cr = cairo_create(surface);
    paint(cr);
    cairo_destroy(cr);
    cairo_surface_finish(surface);
    const cairo_status_t status = cairo_surface_status(surface);
    cairo_surface_destroy(surface);
    if (status != CAIRO_STATUS_SUCCESS) std::remove((svg + ".part").c_str());
    check(status, svg);
    commit(svg + ".part", svg);
  }
  {
    cairo_surface_t* surface =
        cairo_image_surface_create(CAIRO_FORMAT_RGB24, static_cast<int>(width), static_cast<int>(height));
    cairo_t* cr = cairo_create(surface);
    paint(cr);
    cairo_destroy(cr);
    const cairo_status_t status = cairo_surface_write_to_png(surface, (png + ".part").c_str());
    cairo_surface_destroy(surface);
    if (status != CAIRO_STATUS_SUCCESS) std::remove((png + ".part").c_str());
    check(status, png);
    commit(png + ".part", png);
  }
  return {svg, png};
}

// Frames of a polygon morph: n frames of #V by 2 from row-major values.
std::vector<Eigen::MatrixXd> unpack_frames(const std::vector<double>& values, int n_frames, int n_vertices) {
  std::vector<Eigen::MatrixXd> frames;
  for (int f = 0; f < n_frames; ++f) {
    Eigen::MatrixXd frame(n_vertices, 2);
    for (int i = 0; i < n_vertices; ++i)
      for (int c = 0; c < 2; ++c) frame(i, c) = values[(static_cast<std::size_t>(f) * n_vertices + i) * 2 + c];
    frames.push_back(frame);
  }
  return frames;
}

void draw_arms(cairo_t* cr, const std::vector<std::vector<Eigen::MatrixXd>>& panels, const char* const* labels,
               double panel_width, double panel_height) {
  Eigen::Array2d lo = Eigen::Array2d::Constant(1e300), hi = Eigen::Array2d::Constant(-1e300);
  for (const auto& frames : panels)
    for (const auto& f : frames) {
      lo = lo.min(f.colwise().minCoeff().transpose().array());
      hi = hi.max(f.colwise().maxCoeff().transpose().array());
    }
  const double pad = 0.05 * (hi - lo).maxCoeff();
  lo -= pad;
  hi += pad;
  const double scale = std::min(panel_width / (hi(0) - lo(0)), panel_height / (hi(1) - lo(1)));
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 13);
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const double left = kMargin + static_cast<double>(p) * (panel_width + kMargin), top = kMargin + kLabelHeight;
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_move_to(cr, left, kMargin + 16);
    cairo_show_text(cr, labels[p]);
    const View v{scale, lo(0), lo(1), left, top};
    cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, left, top, panel_width, panel_height);
    cairo_stroke(cr);
    const auto& frames = panels[p];
    for (std::size_t f = 0; f < frames.size(); ++f) {
      const double t = frames.size() > 1 ? static_cast<double>(f) / static_cast<double>(frames.size() - 1) : 0.0;
      cairo_set_source_rgba(cr, t, 0.25, 1 - t, 0.85);
      cairo_set_line_width(cr, 1.4);
      const auto& poly = frames[f];
      cairo_move_to(cr, v.x(poly(0, 0)), v.y(poly(0, 1)));
      for (Eigen::Index i = 1; i < poly.rows(); ++i) cairo_line_to(cr, v.x(poly(i, 0)), v.y(poly(i, 1)));
      cairo_close_path(cr);
      cairo_stroke(cr);
    }
  }
}

}  // namespace

std::vector<std::string> write_triangle_figure(const std::string& stem) {
  return write_figure(stem, kWidth, kHeight, draw);
}

std::vector<std::string> write_arm_figure(const std::string& stem) {
  constexpr int kArmFrames = 9;
  const Shape bent = bent_arm(150.0 * kPi / 180.0, 40), straight = bent_arm(0.0, 40);
  const IntrinsicPlan plan = make_intrinsic_plan(bent.V, straight.V, IntrinsicOptions{Anchor::vertex, 0});
  const auto ts = frame_times(kArmFrames);
  BlendProblem linear;
  linear.shapes = {bent.V, straight.V};
  linear.weights = two_shape_weights(kArmFrames);
  const std::vector<std::vector<Eigen::MatrixXd>> panels = {
      unpack_frames(intrinsic_frames_reference(plan, ts), kArmFrames, bent.n_vertices()),
      unpack_frames(blend_reference(linear, 0, kArmFrames), kArmFrames, bent.n_vertices())};
  const char* labels[] = {"intrinsic (edge lengths and angles, closed; section 4.2)", "linear vertex interpolation"};
  const double panel_width = 420, panel_height = 300;
  return write_figure(stem, 2 * panel_width + 3 * kMargin, panel_height + kLabelHeight + 2 * kMargin,
                      [&](cairo_t* cr) { draw_arms(cr, panels, labels, panel_width, panel_height); });
}

}  // namespace morphcl
