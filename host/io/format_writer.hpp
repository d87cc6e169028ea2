#pragma once
// The formats' side of FrameWriter (private to the library). FrameWriter (frame_writer.cpp) checks the blocks,
// names the files, writes them under temporary names, renames them and resumes; a FormatWriter only makes the
// bytes of its format. Each format's file (obj.cpp, ply.cpp, npy.cpp, ...) defines one, made by its make_*_writer.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "io/encode.hpp"
#include "io/output_file.hpp"
#include "morphcl/error.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/io/io.hpp"
#include "morphcl/shape.hpp"

namespace morphcl::detail {

/// Error(software) for a FrameWriter used against its contract.
[[noreturn]] inline void writer_misuse(const std::string& what) { throw Error(Exit::software, "FrameWriter: " + what); }

/// Error(usage) unless the shape can be written in the format: meshes, polygons, skeletons and tetrahedral meshes
/// each have formats of their own (output.cpp).
void check_shape_format(const Shape& shape, FrameFormat format);

/// What a FrameWriter writes: the output, the topology (shapes[0]'s faces), and the run's frames.
struct FrameOutput {
  OutputSpec spec;
  Eigen::MatrixXi faces;
  Eigen::MatrixXi segments;  ///< a skeleton's (Shape::E); 0 rows otherwise
  Eigen::MatrixXi tets;      ///< a tetrahedral mesh's (Shape::T); 0 rows otherwise
  int n_vertices = 0;
  int dim = 3;
  int n_frames = 0;

  /// The global (0-based) frame of the writer's k-th frame.
  int global(int k) const { return spec.frames.empty() ? k : spec.frames[static_cast<std::size_t>(k)]; }
};

/// One frame file of a sequence as it is written: text or bytes gather in `buffer`, which goes to the file once it
/// passes 1 MiB (flush(false)) or at once (flush(true)); write() puts bytes straight into the file.
class FrameFile {
 public:
  explicit FrameFile(OutFile& out) : out_(out) {}

  std::string buffer;

  void flush(bool force) {
    constexpr std::size_t flush_at = 1 << 20;
    if (force || buffer.size() >= flush_at) {
      out_.write(buffer);
      buffer.clear();
    }
  }
  void write(const std::string& bytes) { out_.write(bytes); }
  void write(const void* bytes, std::size_t n) { out_.write(bytes, n); }

 private:
  OutFile& out_;
};

/// `prefix`, then the dim coordinates of vertex i of frame f in the block's precision, then a line end.
/// pad_to: coordinates past dim written as 0 up to this many (a 2-D skeleton's z in OBJ).
inline void vertex_line(FrameFile& file, const char* prefix, const FrameBlock& block, int f, int i, int dim,
                        int pad_to = 0) {
  file.buffer += prefix;
  for (int c = 0; c < dim; ++c) {
    if (c) file.buffer += ' ';
    append_number(file.buffer, block.at(f, i, c), block.precision());
  }
  for (int c = dim; c < pad_to; ++c) file.buffer += " 0";
  file.buffer += '\n';
  file.flush(false);
}

/// `prefix`, then the corners of triangle t numbered from `base`, then a line end.
inline void face_line(FrameFile& file, const char* prefix, const Eigen::MatrixXi& faces, int t, int base) {
  file.buffer += prefix;
  for (int c = 0; c < 3; ++c) {
    if (c) file.buffer += ' ';
    file.buffer += std::to_string(faces(t, c) + base);
  }
  file.buffer += '\n';
  file.flush(false);
}

/// The bytes of one format for one FrameWriter, which calls, in order: for a sequence format write_frame() once per
/// frame (the file is flushed and renamed after it); for a single-file format start() once its file is open,
/// append() per block, and finish() once every frame is there, before the file is renamed into place.
class FormatWriter {
 public:
  explicit FormatWriter(const FrameOutput& output) : output_(output) {}
  virtual ~FormatWriter() = default;
  FormatWriter(const FormatWriter&) = delete;
  FormatWriter& operator=(const FormatWriter&) = delete;

  /// Frame f of the block, the whole of one file.
  virtual void write_frame(FrameFile&, const FrameBlock&, int) { writer_misuse("not a sequence format"); }
  /// What precedes the frames. header_present: the file is a resumed .partial whose header is written already.
  virtual void start(OutFile&, bool /*header_present*/) {}
  virtual void append(OutFile&, const FrameBlock&) { writer_misuse("not a single-file format"); }
  /// What follows the frames.
  virtual void finish(OutFile&) {}

 protected:
  const FrameOutput& output_;  ///< the FrameWriter's, which outlives this
};

using MakeFormatWriter = std::unique_ptr<FormatWriter> (*)(const FrameOutput&);

// One per FrameFormat, each in its format's file.
std::unique_ptr<FormatWriter> make_obj_writer(const FrameOutput& output);
std::unique_ptr<FormatWriter> make_ply_writer(const FrameOutput& output);
std::unique_ptr<FormatWriter> make_off_writer(const FrameOutput& output);
std::unique_ptr<FormatWriter> make_polygon_writer(const FrameOutput& output);
std::unique_ptr<FormatWriter> make_svg_writer(const FrameOutput& output);
std::unique_ptr<FormatWriter> make_npy_writer(const FrameOutput& output);
std::unique_ptr<FormatWriter> make_pc2_writer(const FrameOutput& output);
std::unique_ptr<FormatWriter> make_mdd_writer(const FrameOutput& output);
std::unique_ptr<FormatWriter> make_glb_writer(const FrameOutput& output);
std::unique_ptr<FormatWriter> make_usda_writer(const FrameOutput& output);
std::unique_ptr<FormatWriter> make_vtu_writer(const FrameOutput& output);
std::unique_ptr<FormatWriter> make_msh_writer(const FrameOutput& output);
/// A shard file of any single-file format (shard.cpp), used when spec.shard.count > 0.
std::unique_ptr<FormatWriter> make_shard_writer(const FrameOutput& output);

/// NPY version 1.0: magic, version, header length, and the header dict padded to a multiple of 64 bytes; the
/// values follow. find_resumable compares a .partial file's header with it.
std::string npy_header(Precision precision, int n_frames, int n_vertices, int dim);

}  // namespace morphcl::detail
