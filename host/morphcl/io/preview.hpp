#pragma once
// Previews: a contact sheet of chosen frames of a mesh morph, drawn by a small deterministic CPU rasterizer of our
// own (z-buffer, flat shading) and written as PNG. The same inputs give the same pixels on every run.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "morphcl/frames.hpp"
#include "morphcl/shape.hpp"

namespace morphcl {

/// An 8-bit RGB picture: height by width by 3 bytes, row-major, top row first.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;

  Image() = default;
  Image(int w, int h, std::uint8_t fill = 255)
      : width(w), height(h), rgb(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3, fill) {}
  std::uint8_t* at(int x, int y) { return rgb.data() + (static_cast<std::size_t>(y) * width + x) * 3; }
  const std::uint8_t* at(int x, int y) const { return rgb.data() + (static_cast<std::size_t>(y) * width + x) * 3; }
};

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

/// Fills triangles F (#F by 3) of screen-space vertices S (#V by 3: x to the right and y downwards in pixels, the
/// third column a depth where smaller is nearer) into `image`, with a depth test against `depth` (width * height,
/// row-major; +infinity where nothing is drawn yet). A pixel belongs to a triangle when its centre (x + 0.5, y + 0.5)
/// is inside; a centre exactly on an edge goes to one side only (a tie rule on the edge's direction), so triangles
/// sharing an edge cover each pixel once. A nearer fragment replaces a farther one; of equally near ones the
/// first drawn stays. Triangle k gets colour colors[k]. Zero-area triangles draw nothing.
void rasterize_triangles(const Eigen::MatrixXd& S, const Eigen::MatrixXi& F, const std::vector<Rgb>& colors,
                         Image& image, std::vector<double>& depth);

/// An orthographic camera: a fixed view direction (from the viewer towards the scene), fitted to a bounding box.
/// The view looks along -(1, -1.6, 1.1) normalised, i.e. from the +x, -y, +z side, with +z up on the screen: a
/// z-up mesh is seen from the front right, a little from above. The light comes from the viewer's upper left.
struct Camera {
  Eigen::Matrix3d rotation;  ///< rows: screen right, screen up, towards the viewer (world -> view)
  Eigen::Vector3d center;    ///< world point at the picture's centre
  double scale = 1;          ///< pixels per world unit
  int width = 0, height = 0;

  /// Screen coordinates of V (#V by 3): x right, y down in pixels, depth (smaller is nearer).
  Eigen::MatrixXd project(const Eigen::MatrixXd& V) const;
};

/// The camera of the fixed view that fits every frame (each #V by 3) into width by height pixels with a margin of
/// 6%; one camera for all, so the frames compare.
Camera fit_camera(const std::vector<Eigen::MatrixXd>& frames, int width, int height);

/// One frame V (#V by 3) of the mesh F (#F by 3), flat shaded by each face's normal against the fixed light
/// (two-sided: a face seen from behind is lit as if it faced the viewer), on a white background.
Image render_mesh(const Eigen::MatrixXi& F, const Eigen::MatrixXd& V, const Camera& camera);

/// Which frames a preview shows: up to k of n_frames, evenly spaced, always the first and the last (0-based,
/// increasing, no repeats): round(j (n - 1) / (k - 1)) for j = 0 .. k - 1.
std::vector<int> preview_frame_indices(int n_frames, int k);

struct PreviewOptions {
  int tile = 192;      ///< each frame's square tile, in pixels
  int columns = 4;     ///< tiles per row (fewer when there are fewer frames)
  bool labels = true;  ///< the frame number (1-based) in each tile's corner
};

/// Frames chosen for a preview, collected from a FrameSink stream: only the chosen frames are copied.
class PreviewCapture {
 public:
  /// Keeps `indices` (0-based frame numbers of the run, as preview_frame_indices gives).
  explicit PreviewCapture(std::vector<int> indices);
  /// Copies the chosen frames that `block` holds.
  void operator()(const FrameBlock& block);
  const std::vector<int>& indices() const { return indices_; }
  /// #V by dim, one per index, in the order of indices(); complete once every block has been seen.
  const std::vector<Eigen::MatrixXd>& frames() const { return frames_; }
  bool complete() const;

 private:
  std::vector<int> indices_;
  std::vector<Eigen::MatrixXd> frames_;
  std::vector<bool> seen_;
};

/// A contact sheet of mesh frames (each #V by 3, faces F): a grid of tiles, all through one camera fitted to every
/// frame, each labelled with labels[k] when options.labels (digits, '.', '=', 't' and '/' are drawn; other
/// characters leave a gap). Frame k goes to row k / columns, column k % columns.
Image mesh_contact_sheet(const Eigen::MatrixXi& F, const std::vector<Eigen::MatrixXd>& frames,
                         const std::vector<std::string>& labels, const PreviewOptions& options = {});

/// The same of skeleton frames (each #V by 2, seen from above, or #V by 3, in the meshes' view) with segments E
/// (#E by 2): each segment a capsule of options.tile / 96 pixels' radius (at least 1), each joint a disc, nearer
/// parts darker.
Image skeleton_contact_sheet(const Eigen::MatrixXi& E, const std::vector<Eigen::MatrixXd>& frames,
                             const std::vector<std::string>& labels, const PreviewOptions& options = {});
/// One frame of a skeleton through `camera`: segments as capsules of `radius` pixels, joints as discs, z-buffered.
Image render_skeleton(const Eigen::MatrixXi& E, const Eigen::MatrixXd& V, const Camera& camera, double radius);

/// Writes `image` as PNG to path, through <path>.part renamed when complete (Error(cant_create) otherwise).
void write_png(const std::string& path, const Image& image);
/// Reads a PNG as RGB (Error(no_input) when missing or unreadable), e.g. to compare with a golden image.
Image read_png(const std::string& path);

/// Writes the contact sheet of a mesh or skeleton morph's chosen frames to path (PNG, via .part), labelled with the
/// 1-based frame numbers frame_indices[k] + 1. A 2-D polygon topology is refused (Error(usage)): the library draws
/// meshes and skeletons; the command line draws polygons with cairo.
void write_preview(const std::string& path, const Shape& topology, const std::vector<int>& frame_indices,
                   const std::vector<Eigen::MatrixXd>& frames, const PreviewOptions& options = {});

/// Something that writes a preview for a topology and its captured frames (write_preview, or the command line's,
/// which also draws 2-D polygons).
using PreviewWriter =
    std::function<void(const std::string& path, const Shape& topology, const std::vector<int>& frame_indices,
                       const std::vector<Eigen::MatrixXd>& frames)>;

}  // namespace morphcl
