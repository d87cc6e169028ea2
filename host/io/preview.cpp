// Previews: a deterministic CPU rasterizer (z-buffer, flat shading), contact sheets, PNG through stb.
#include "morphcl/io/preview.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <system_error>

#include "morphcl/error.hpp"
#include "morphcl/io/io.hpp"
#include "morphcl/tet.hpp"

#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

namespace morphcl {
namespace {

// Twice the signed area of the triangle (a, b, p); its sign says on which side of a -> b the point p lies.
inline double edge(double ax, double ay, double bx, double by, double px, double py) {
  return (bx - ax) * (py - ay) - (by - ay) * (px - ax);
}

// Whether a pixel centre exactly on edge a -> b belongs to this triangle: each direction of an edge is taken by
// exactly one of its two orientations, so the two triangles that share it never both draw the pixel.
inline bool owns_edge(double ax, double ay, double bx, double by) {
  const double dy = by - ay, dx = bx - ax;
  return dy > 0 || (dy == 0 && dx > 0);
}

constexpr double kMargin = 0.06;
constexpr double kAmbient = 0.22;
const Eigen::Vector3d kBaseColor(0.62, 0.74, 0.92);
const Eigen::Vector3d kSkeletonColor(0.22, 0.36, 0.62);
const Rgb kLabelColor{40, 40, 40};
const Rgb kGridColor{200, 200, 200};

Eigen::Matrix3d view_rotation() {
  const Eigen::Vector3d toward_viewer = Eigen::Vector3d(1.0, -1.6, 1.1).normalized();
  const Eigen::Vector3d right = Eigen::Vector3d::UnitZ().cross(toward_viewer).normalized();
  const Eigen::Vector3d up = toward_viewer.cross(right);
  Eigen::Matrix3d r;
  r.row(0) = right.transpose();
  r.row(1) = up.transpose();
  r.row(2) = toward_viewer.transpose();
  return r;
}

// The light, in view coordinates: from the viewer's upper left.
const Eigen::Vector3d kLight = Eigen::Vector3d(-0.45, 0.55, 0.70).normalized();

// A 3 by 5 pixel font for frame labels: each glyph is 5 rows of 3 bits, the high bit on the left.
struct Glyph {
  char c;
  std::uint8_t rows[5];
};
constexpr Glyph kFont[] = {
    {'0', {7, 5, 5, 5, 7}}, {'1', {2, 6, 2, 2, 7}}, {'2', {7, 1, 7, 4, 7}}, {'3', {7, 1, 3, 1, 7}},
    {'4', {5, 5, 7, 1, 1}}, {'5', {7, 4, 7, 1, 7}}, {'6', {7, 4, 7, 5, 7}}, {'7', {7, 1, 2, 2, 2}},
    {'8', {7, 5, 7, 5, 7}}, {'9', {7, 5, 7, 1, 7}}, {'.', {0, 0, 0, 0, 2}}, {'=', {0, 7, 0, 7, 0}},
    {'t', {2, 7, 2, 2, 3}}, {'/', {1, 1, 2, 4, 4}},
};

void fill_rect(Image& image, int x0, int y0, int w, int h, Rgb color) {
  for (int y = std::max(0, y0); y < std::min(image.height, y0 + h); ++y)
    for (int x = std::max(0, x0); x < std::min(image.width, x0 + w); ++x) {
      std::uint8_t* p = image.at(x, y);
      p[0] = color.r;
      p[1] = color.g;
      p[2] = color.b;
    }
}

// Draws `text` at (x, y) with glyph pixels of `scale` by `scale`; unknown characters leave a gap.
void draw_label(Image& image, int x, int y, const std::string& text, int scale) {
  for (const char ch : text) {
    for (const Glyph& g : kFont) {
      if (g.c != ch) continue;
      for (int row = 0; row < 5; ++row)
        for (int col = 0; col < 3; ++col)
          if (g.rows[row] & (4 >> col)) fill_rect(image, x + col * scale, y + row * scale, scale, scale, kLabelColor);
    }
    x += 4 * scale;
  }
}

std::uint8_t to_byte(double v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); }

void commit(const std::string& part, const std::string& path) {
  std::error_code error;
  std::filesystem::rename(part, path, error);
  if (error) {
    std::remove(part.c_str());
    throw Error(Exit::cant_create, "cannot rename " + part + " to " + path + ": " + error.message());
  }
}

}  // namespace

void rasterize_triangles(const Eigen::MatrixXd& S, const Eigen::MatrixXi& F, const std::vector<Rgb>& colors,
                         Image& image, std::vector<double>& depth) {
  if (static_cast<Eigen::Index>(colors.size()) != F.rows() ||
      depth.size() != static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height))
    throw Error(Exit::software, "rasterize_triangles: one colour per face and one depth per pixel are expected");
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= S.rows()))
    throw Error(Exit::software, "rasterize_triangles: a face index is out of range");
  for (Eigen::Index k = 0; k < F.rows(); ++k) {
    int ia = F(k, 0), ib = F(k, 1), ic = F(k, 2);
    const double area = edge(S(ia, 0), S(ia, 1), S(ib, 0), S(ib, 1), S(ic, 0), S(ic, 1));
    if (!(std::abs(area) > 0) || !std::isfinite(area)) continue;
    // One orientation for every triangle, so "inside" is all three edge functions non-negative.
    if (area < 0) std::swap(ib, ic);
    const double ax = S(ia, 0), ay = S(ia, 1), az = S(ia, 2);
    const double bx = S(ib, 0), by = S(ib, 1), bz = S(ib, 2);
    const double cx = S(ic, 0), cy = S(ic, 1), cz = S(ic, 2);
    const double area_abs = std::abs(area);
    const bool own_ab = owns_edge(ax, ay, bx, by), own_bc = owns_edge(bx, by, cx, cy),
               own_ca = owns_edge(cx, cy, ax, ay);
    // Pixels whose centres can be inside: centre x + 0.5 in [min x, max x].
    // Clamped as doubles first, so that far-off corners never overflow an int.
    auto pixel = [](double v, int limit) { return static_cast<int>(std::clamp(v, -1.0, static_cast<double>(limit))); };
    const int x0 = std::max(0, pixel(std::ceil(std::min({ax, bx, cx}) - 0.5), image.width));
    const int x1 = std::min(image.width - 1, pixel(std::floor(std::max({ax, bx, cx}) - 0.5), image.width));
    const int y0 = std::max(0, pixel(std::ceil(std::min({ay, by, cy}) - 0.5), image.height));
    const int y1 = std::min(image.height - 1, pixel(std::floor(std::max({ay, by, cy}) - 0.5), image.height));
    const Rgb color = colors[static_cast<std::size_t>(k)];
    for (int y = y0; y <= y1; ++y) {
      const double py = y + 0.5;
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5;
        const double wa = edge(bx, by, cx, cy, px, py);  // weight of a: the edge opposite it
        const double wb = edge(cx, cy, ax, ay, px, py);
        const double wc = edge(ax, ay, bx, by, px, py);
        if (wa < 0 || wb < 0 || wc < 0) continue;
        if ((wa == 0 && !own_bc) || (wb == 0 && !own_ca) || (wc == 0 && !own_ab)) continue;
        const double z = (wa * az + wb * bz + wc * cz) / area_abs;
        double& d = depth[static_cast<std::size_t>(y) * image.width + x];
        if (!(z < d)) continue;
        d = z;
        std::uint8_t* p = image.at(x, y);
        p[0] = color.r;
        p[1] = color.g;
        p[2] = color.b;
      }
    }
  }
}

Eigen::MatrixXd Camera::project(const Eigen::MatrixXd& V) const {
  Eigen::MatrixXd S(V.rows(), 3);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const Eigen::Vector3d p = rotation * (V.row(i).transpose() - center);
    S(i, 0) = 0.5 * width + scale * p(0);
    S(i, 1) = 0.5 * height - scale * p(1);
    S(i, 2) = -p(2);
  }
  return S;
}

namespace {

// fit_camera for a given view: `rotation` world -> view.
Camera fit_view(const Eigen::Matrix3d& rotation, const std::vector<Eigen::MatrixXd>& frames, int width, int height) {
  Camera camera;
  camera.rotation = rotation;
  camera.width = width;
  camera.height = height;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& V : frames) {
    if (V.cols() != 3) throw Error(Exit::usage, "a 3-D preview needs frames of #V by 3");
    for (Eigen::Index i = 0; i < V.rows(); ++i) {
      const Eigen::Vector3d p = camera.rotation * V.row(i).transpose();
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  if (!(lo.array() <= hi.array()).all()) {  // no vertices, or not finite
    camera.center.setZero();
    return camera;
  }
  camera.center = camera.rotation.transpose() * (0.5 * (lo + hi));
  const double ex = hi(0) - lo(0), ey = hi(1) - lo(1);
  const double sx = ex > 0 ? (1 - 2 * kMargin) * width / ex : std::numeric_limits<double>::infinity();
  const double sy = ey > 0 ? (1 - 2 * kMargin) * height / ey : std::numeric_limits<double>::infinity();
  camera.scale = std::min(sx, sy);
  if (!std::isfinite(camera.scale)) camera.scale = 1;
  return camera;
}

// Frames of #V by 2 as #V by 3 with z = 0; #V by 3 as they are.
std::vector<Eigen::MatrixXd> as_3d(const std::vector<Eigen::MatrixXd>& frames) {
  std::vector<Eigen::MatrixXd> out;
  for (const auto& V : frames) {
    if (V.cols() == 3) {
      out.push_back(V);
      continue;
    }
    if (V.cols() != 2) throw Error(Exit::usage, "a preview needs frames of #V by 2 or #V by 3");
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(V.rows(), 3);
    W.leftCols(2) = V;
    out.push_back(W);
  }
  return out;
}

// The contact sheet's grid: tile k drawn by render(k), labels, and the rules between tiles.
template <class Render>
Image contact_sheet(int n, const Render& render, const std::vector<std::string>& labels, const PreviewOptions& options) {
  const int columns = std::min(options.columns, n), rows = (n + columns - 1) / columns;
  Image sheet(columns * options.tile, rows * options.tile);
  const int scale = std::max(1, options.tile / 96);
  for (int k = 0; k < n; ++k) {
    const Image tile = render(k);
    const int left = (k % columns) * options.tile, top = (k / columns) * options.tile;
    for (int y = 0; y < tile.height; ++y)
      std::copy(tile.at(0, y), tile.at(0, y) + 3 * tile.width, sheet.at(left, top + y));
    if (options.labels && k < static_cast<int>(labels.size()))
      draw_label(sheet, left + 3 * scale, top + 3 * scale, labels[static_cast<std::size_t>(k)], scale);
    // A one-pixel rule on each tile's right and bottom edges separates the frames.
    fill_rect(sheet, left + options.tile - 1, top, 1, options.tile, kGridColor);
    fill_rect(sheet, left, top + options.tile - 1, options.tile, 1, kGridColor);
  }
  return sheet;
}

void check_sheet(const std::vector<Eigen::MatrixXd>& frames, const PreviewOptions& options) {
  if (frames.empty()) throw Error(Exit::usage, "a contact sheet needs at least one frame");
  if (options.tile < 8 || options.columns < 1)
    throw Error(Exit::usage, "a preview tile of at least 8 pixels and one column is expected");
}

}  // namespace

Camera fit_camera(const std::vector<Eigen::MatrixXd>& frames, int width, int height) {
  return fit_view(view_rotation(), frames, width, height);
}

Image render_mesh(const Eigen::MatrixXi& F, const Eigen::MatrixXd& V, const Camera& camera) {
  Image image(camera.width, camera.height);
  std::vector<double> depth(static_cast<std::size_t>(camera.width) * camera.height,
                            std::numeric_limits<double>::infinity());
  std::vector<Rgb> colors(static_cast<std::size_t>(F.rows()));
  for (Eigen::Index k = 0; k < F.rows(); ++k) {
    const Eigen::Vector3d a = V.row(F(k, 0)).transpose(), b = V.row(F(k, 1)).transpose(),
                          c = V.row(F(k, 2)).transpose();
    Eigen::Vector3d n = camera.rotation * (b - a).cross(c - a);
    const double length = n.norm();
    double intensity = kAmbient;
    if (length > 0) {
      n /= length;
      if (n(2) < 0) n = -n;  // two-sided: lit as if it faced the viewer
      intensity += (1 - kAmbient) * std::max(0.0, n.dot(kLight));
    }
    colors[static_cast<std::size_t>(k)] = {to_byte(kBaseColor(0) * intensity), to_byte(kBaseColor(1) * intensity),
                                           to_byte(kBaseColor(2) * intensity)};
  }
  rasterize_triangles(camera.project(V), F, colors, image, depth);
  return image;
}

Image render_skeleton(const Eigen::MatrixXi& E, const Eigen::MatrixXd& V, const Camera& camera, double radius) {
  Image image(camera.width, camera.height);
  std::vector<double> depth(static_cast<std::size_t>(camera.width) * camera.height,
                            std::numeric_limits<double>::infinity());
  const Eigen::MatrixXd S = camera.project(V);
  // Depth cue: nearer parts darker, over the span of the frame's depths.
  double near = std::numeric_limits<double>::infinity(), far = -near;
  for (Eigen::Index i = 0; i < S.rows(); ++i) {
    near = std::min(near, S(i, 2));
    far = std::max(far, S(i, 2));
  }
  const double span = far > near ? far - near : 1.0;
  const auto plot = [&](int x, int y, double z) {
    if (x < 0 || y < 0 || x >= camera.width || y >= camera.height) return;
    double& d = depth[static_cast<std::size_t>(y) * camera.width + x];
    if (!(z < d)) return;
    d = z;
    const double shade = 0.55 + 0.45 * (z - near) / span;  // 0.55 nearest, 1 farthest
    std::uint8_t* p = image.at(x, y);
    p[0] = to_byte(kSkeletonColor(0) * shade);
    p[1] = to_byte(kSkeletonColor(1) * shade);
    p[2] = to_byte(kSkeletonColor(2) * shade);
  };
  // A capsule per segment: every pixel centre within `radius` of the segment, at the depth of its nearest point;
  // a joint (an end of a segment) is a disc of 1.6 radius.
  const auto capsule = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r) {
    if (!a.allFinite() || !b.allFinite()) return;
    const int x0 = static_cast<int>(std::floor(std::min(a(0), b(0)) - r)),
              x1 = static_cast<int>(std::ceil(std::max(a(0), b(0)) + r));
    const int y0 = static_cast<int>(std::floor(std::min(a(1), b(1)) - r)),
              y1 = static_cast<int>(std::ceil(std::max(a(1), b(1)) + r));
    const Eigen::Vector2d ab = (b - a).head<2>();
    const double length2 = ab.squaredNorm();
    for (int y = std::max(0, y0); y <= std::min(camera.height - 1, y1); ++y)
      for (int x = std::max(0, x0); x <= std::min(camera.width - 1, x1); ++x) {
        const Eigen::Vector2d p(x + 0.5, y + 0.5);
        const double u = length2 > 0 ? std::clamp((p - a.head<2>()).dot(ab) / length2, 0.0, 1.0) : 0.0;
        const Eigen::Vector3d q = a + u * (b - a);
        if ((p - q.head<2>()).squaredNorm() <= r * r) plot(x, y, q(2));
      }
  };
  for (Eigen::Index k = 0; k < E.rows(); ++k) {
    const Eigen::Vector3d a = S.row(E(k, 0)).transpose(), b = S.row(E(k, 1)).transpose();
    capsule(a, b, radius);
    capsule(a, a, 1.6 * radius);
    capsule(b, b, 1.6 * radius);
  }
  return image;
}

std::vector<int> preview_frame_indices(int n_frames, int k) {
  if (n_frames < 1 || k < 1) throw Error(Exit::usage, "a preview needs at least one frame to show");
  std::vector<int> indices;
  if (k >= n_frames) {
    for (int f = 0; f < n_frames; ++f) indices.push_back(f);
    return indices;
  }
  if (k == 1) return {0};
  const long long span = n_frames - 1, steps = k - 1;
  for (long long j = 0; j < k; ++j) indices.push_back(static_cast<int>((2 * j * span + steps) / (2 * steps)));
  return indices;
}

PreviewCapture::PreviewCapture(std::vector<int> indices)
    : indices_(std::move(indices)), frames_(indices_.size()), seen_(indices_.size(), false) {}

void PreviewCapture::operator()(const FrameBlock& block) {
  for (std::size_t k = 0; k < indices_.size(); ++k) {
    const int f = indices_[k] - block.first_frame;
    if (f < 0 || f >= block.n_frames) continue;
    Eigen::MatrixXd& m = frames_[k];
    m.resize(block.n_vertices, block.dim);
    for (int i = 0; i < block.n_vertices; ++i)
      for (int c = 0; c < block.dim; ++c) m(i, c) = block.at(f, i, c);
    seen_[k] = true;
  }
}

bool PreviewCapture::complete() const {
  return std::all_of(seen_.begin(), seen_.end(), [](bool b) { return b; });
}

Image mesh_contact_sheet(const Eigen::MatrixXi& F, const std::vector<Eigen::MatrixXd>& frames,
                         const std::vector<std::string>& labels, const PreviewOptions& options) {
  check_sheet(frames, options);
  const Camera camera = fit_camera(frames, options.tile, options.tile);
  return contact_sheet(
      static_cast<int>(frames.size()),
      [&](int k) { return render_mesh(F, frames[static_cast<std::size_t>(k)], camera); }, labels, options);
}

Image skeleton_contact_sheet(const Eigen::MatrixXi& E, const std::vector<Eigen::MatrixXd>& frames,
                             const std::vector<std::string>& labels, const PreviewOptions& options) {
  check_sheet(frames, options);
  const std::vector<Eigen::MatrixXd> frames3 = as_3d(frames);
  // 2-D skeletons from above (x right, y up), 3-D ones from the meshes' view.
  const Camera camera = fit_view(frames.front().cols() == 2 ? Eigen::Matrix3d::Identity() : view_rotation(),
                                 frames3, options.tile, options.tile);
  const double radius = std::max(1.0, options.tile / 96.0);
  return contact_sheet(
      static_cast<int>(frames.size()),
      [&](int k) { return render_skeleton(E, frames3[static_cast<std::size_t>(k)], camera, radius); }, labels,
      options);
}

void write_png(const std::string& path, const Image& image) {
  const auto parent = std::filesystem::path(path).parent_path();
  std::error_code error;
  if (!parent.empty()) std::filesystem::create_directories(parent, error);
  if (error) throw Error(Exit::cant_create, "cannot create " + parent.string() + ": " + error.message());
  const std::string part = create_temporary(path);  // says why when the folder is not writable
  if (image.width < 1 || image.height < 1 ||
      !stbi_write_png(part.c_str(), image.width, image.height, 3, image.rgb.data(), image.width * 3)) {
    std::remove(part.c_str());
    throw Error(Exit::cant_create, "cannot write " + part);
  }
  commit(part, path);
}

Image read_png(const std::string& path) {
  int w = 0, h = 0, channels = 0;
  unsigned char* data = stbi_load(path.c_str(), &w, &h, &channels, 3);
  if (!data) throw Error(Exit::no_input, "cannot read " + path + " as PNG: " + stbi_failure_reason());
  Image image(w, h);
  std::copy(data, data + image.rgb.size(), image.rgb.begin());
  stbi_image_free(data);
  return image;
}

void write_preview(const std::string& path, const Shape& topology, const std::vector<int>& frame_indices,
                   const std::vector<Eigen::MatrixXd>& frames, const PreviewOptions& options) {
  if (topology.is_polygon())
    throw Error(Exit::usage,
                path + ": the library draws previews of meshes; 2-D polygons are drawn by the command line");
  std::vector<std::string> labels;
  for (const int f : frame_indices) labels.push_back(std::to_string(f + 1));
  // A tetrahedral mesh is drawn by its boundary surface.
  write_png(path, topology.is_skeleton()   ? skeleton_contact_sheet(topology.E, frames, labels, options)
                  : topology.is_tet_mesh() ? mesh_contact_sheet(boundary_faces(topology.T), frames, labels, options)
                                           : mesh_contact_sheet(topology.F, frames, labels, options));
}

}  // namespace morphcl
