#pragma once
// Reading shapes, masks and weights; writing frames. Every input error names the file, the line (or byte
// offset) and what was expected, and carries a sysexits.h code (see error.hpp).
#include <memory>
#include <string>
#include <vector>

#include "error.hpp"
#include "frames.hpp"
#include "shape.hpp"

namespace morphcl {

/// Shape files by extension: .obj (tinyobjloader, vertex order kept), .off, .ply (ASCII or binary
/// little-endian), .txt/.xy (a 2-D polygon: one "x y" per line, '#' comments and blank lines ignored).
/// Faces with more than three corners are split into a fan (corner 0, k, k+1). Throws Error:
/// no_input (missing/unreadable), data (malformed), usage (unknown extension).
Shape read_shape(const std::string& path);
Shape read_obj(const std::string& path);
Shape read_off(const std::string& path);
Shape read_ply(const std::string& path);
Shape read_polygon(const std::string& path);

/// Throws Error(data) unless every shape has shapes[0]'s vertex count, dimension and face list; the message
/// names the shape (its source) and the first count or face that differs.
void check_correspondence(const std::vector<Shape>& shapes);

/// A mask file: one value per line (blank lines and '#' comments ignored), exactly n_vertices of them, each a
/// finite number in [0, 1]. Returns #V values.
Eigen::VectorXd read_mask(const std::string& path, int n_vertices);

/// A vertex index file: one 0-based index in [0, n_vertices) per line (blank lines and '#' comments ignored), at least
/// one. Errors name the file and line.
std::vector<int> read_indices(const std::string& path, int n_vertices);

/// A weights file: one row per frame, one whitespace-separated column per shape (n_shapes values, finite),
/// blank lines and '#' comments ignored; at least one row. Returns #frames by #shapes.
Eigen::MatrixXd read_weights(const std::string& path, int n_shapes);

/// Output formats of a frame sequence. obj, ply and off are for meshes; polygon (.txt) and svg for 2-D polygons
/// only; npy for both. An svg frame is a standalone SVG 1.1 document: a viewBox fitted to that frame's bounding
/// box with a margin of 5% of its larger side, +y up (a scale(1,-1) group), and one closed <polygon> with
/// fill="none", a stroke width relative to the frame's size and its points "x,y x,y ..." written like txt's.
enum class FrameFormat { obj, ply, off, polygon, npy, svg };

/// Parses "obj|ply|off|txt|svg|npy", in any case (throws Error(usage) otherwise).
FrameFormat parse_frame_format(const std::string& name);
/// The format an output path's extension implies (.obj .ply .off .txt/.xy .svg .npy, in any case), or the fallback
/// when it has none of ours.
FrameFormat frame_format_from_path(const std::string& path, FrameFormat fallback);
/// The file extension of a format, without the dot ("txt" for polygon, "svg" for svg); parse_frame_format reads it
/// back.
const char* extension_of(FrameFormat format);

/// Where frames go. `output` is a directory (frames named <stem>.0001.<ext> inside it), a printf pattern with
/// one %d conversion (name.%04d.obj), a file name whose extension is ours (name.obj -> name.0001.obj,
/// name.npy -> one NPY file), as documented in README; with format npy a directory gives DIR/<stem>.npy. A format that
/// contradicts the output's extension (x.obj with ply) is a usage error.
struct OutputSpec {
  FrameFormat format = FrameFormat::obj;
  std::string pattern;  ///< printf pattern with one integer conversion, or the NPY file's path
};
OutputSpec make_output_spec(const std::string& output, const std::string& format_name, const std::string& stem,
                            const Shape& first_shape, int n_frames);

/// The path of frame number `frame` (0-based; files are numbered from 1) of a sequence of n_frames: padding of
/// 4 digits, wider when n_frames > 9999, when the pattern is the default one.
std::string frame_path(const OutputSpec& spec, int frame);

/// Writes blocks of frames as they arrive: contiguous, in increasing order, matching the topology (Error(software)
/// otherwise). Each file is written under a temporary name (<name>.part) and renamed by finish(), so an
/// interrupted run never leaves a file that looks finished; finish() renames the complete frames of a sequence and
/// then throws Error(io) if frames are missing (an NPY file is kept only whole). Frames keep shapes[0]'s faces.
/// OBJ/OFF/TXT write %.9g (float) or %.17g (double); PLY is binary little-endian; NPY is one file of
/// shape (#frames, #V, dim), '<f4' or '<f8', that numpy.load reads.
class FrameWriter {
 public:
  FrameWriter(OutputSpec spec, const Shape& topology, int n_frames);
  ~FrameWriter();
  FrameWriter(const FrameWriter&) = delete;
  FrameWriter& operator=(const FrameWriter&) = delete;

  void write(const FrameBlock& block);
  /// Renames what is complete into place and returns the paths written. Throws Error(io) when frames are missing.
  std::vector<std::string> finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace morphcl
