#pragma once
// Reading shapes, masks and weights; writing frames. Every input error names the file, the line (or byte
// offset) and what was expected, and carries a sysexits.h code (see error.hpp).
#include <memory>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "morphcl/error.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/shape.hpp"

namespace morphcl {

/// Shape files by extension: .obj (vertex order kept; read by a strict pass of our own, whose faces tinyobjloader
/// must read the same in the tests and under the fuzzer), .off, .ply (ASCII or binary
/// little-endian), .txt/.xy (a 2-D polygon: one "x y" per line, '#' comments and blank lines ignored).
/// Faces with more than three corners are split into a fan (corner 0, k, k+1). An .obj of 'l' elements and no
/// faces is a skeleton (Shape::E: an 'l' of k vertices gives k - 1 segments), 2-D when every 'v' line has two
/// numbers ('v x y', a skeleton's only); in a file with faces, 'l' elements are left out.
/// Tetrahedral meshes (Shape::T, 3-D, no faces): .msh, .mesh, .node/.ele, .vtu (below), vertex order kept,
/// tetrahedra in file order. A tetrahedron whose corner is out of range or names a vertex twice is an error naming
/// it; an inverted one is not (the methods report those). Throws Error:
/// no_input (missing/unreadable), data (malformed), usage (unknown extension).
Shape read_shape(const std::string& path);
/// read_shape of every path, in order, up to `at_once` of them at the same time on as many threads (at most the
/// host's cores, 8 at most; 1: one after another on this thread), each thread a contiguous run of the paths. The
/// error of the first path that fails is thrown, as a loop of read_shape would, once every thread has stopped.
/// Reading an OBJ holds about twice its size while it runs (its text beside the arrays parsed from it), and k at
/// once hold k such peaks (two 78 MB OBJs on two cores: 0.7-0.9 s instead of 0.9-1.3 one after the other).
std::vector<Shape> read_shapes(const std::vector<std::string>& paths, int at_once = 1);
Shape read_obj(const std::string& path);
Shape read_off(const std::string& path);
Shape read_ply(const std::string& path);
Shape read_polygon(const std::string& path);
/// Gmsh .msh, ASCII version 2.2 (2.0 and 2.1 alike) or 4.1: the $Nodes, as vertices in file order (node tags,
/// contiguous or not, become 0..#V-1 in that order), and the 4-node tetrahedra (element type 4) of $Elements; other
/// elements (points, lines, triangles, ...) and other sections are left out. A file without tetrahedra, a binary
/// file, MSH 4.0 and an element naming a node tag that $Nodes lacks are errors.
Shape read_msh(const std::string& path);
/// MEDIT .mesh, ASCII (MeshVersionFormatted 1, 2 or 3): `Dimension 3`, `Vertices` (x y z ref) and `Tetrahedra`
/// (four 1-based vertex indices and a ref); keywords in any case, '#' comments, references ignored; the other
/// sections (Triangles, Edges, Corners, Ridges, Required*, Normals, ...) are left out; reading stops at `End`.
Shape read_medit(const std::string& path);
/// TetGen's pair x.node and x.ele (either path names both): the .node's points (`n 3 attributes markers`, then `i x y
/// z ...`, numbered consecutively from 0 or 1) and the .ele's tetrahedra (`n 4|10 attribute`, then `i a b c d ...`:
/// the first four nodes are the corners), numbered as the .node's first point is. Attributes, boundary markers
/// and the extra nodes of second-order tetrahedra are left out; '#' starts a comment.
Shape read_tetgen(const std::string& path);
/// VTK XML UnstructuredGrid .vtu, one <Piece>, DataArrays ASCII or inline binary (base64 of a UInt32 or UInt64
/// byte count and the values, byte_order as the file says; not compressed, not appended): the Points and the
/// VTK_TETRA cells (type 10) as a tetrahedral mesh, other cells left out; a file without tetrahedra gives its
/// VTK_TRIANGLE cells (type 5) as a triangle mesh, and one with neither is an error.
Shape read_vtu(const std::string& path);

/// Throws Error(data) unless every shape has shapes[0]'s vertex count, dimension, face list, segment list and
/// tetrahedron list; the message names the shape (its source) and the first count, face, segment or tetrahedron that
/// differs.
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

/// Output formats. obj, ply and off are sequences of mesh files; polygon (.txt) and svg sequences of 2-D polygons
/// only; npy is one file for both. An svg frame is a standalone SVG 1.1 document: a viewBox fitted to that frame's
/// bounding box with a margin of 5% of its larger side, +y up (a scale(1,-1) group), and one closed <polygon> with
/// fill="none", a stroke width relative to the frame's size and its points "x,y x,y ..." written like txt's.
/// The animation formats are single files of float32 positions: pc2 (point cache, little-endian), mdd (big-endian),
/// glb (glTF 2.0 binary: frame 0 as the mesh, one morph target per frame, one-hot weights animated LINEAR; meshes
/// only) and usda (USD text: a Mesh prim whose point3f points have one time sample per frame, float32 values
/// written with 9 digits). pc2, mdd, usda and npy take meshes and polygons (a polygon's z is 0; in usda it is one
/// face). Tetrahedral meshes go to vtu and msh, sequences of one file per frame: vtu a VTK XML UnstructuredGrid
/// (ASCII; the points Float32 or Float64 as the blocks' precision, written like obj's; the tetrahedra as VTK_TETRA
/// cells; a triangle mesh's faces as VTK_TRIANGLE), msh a Gmsh ASCII 2.2 file (nodes numbered from 1, each
/// tetrahedron an element of type 4; tetrahedral meshes only); and to npy, pc2, mdd (points alone) and usda (a Mesh
/// prim of the boundary surface, boundary_faces in tet.hpp, whose points are every vertex).
enum class FrameFormat { obj, ply, off, polygon, npy, svg, pc2, mdd, glb, usda, vtu, msh };

/// Parses "obj|ply|off|txt|svg|npy|pc2|mdd|glb|usda|vtu|msh", in any case (throws Error(usage) otherwise).
FrameFormat parse_frame_format(const std::string& name);
/// The format an output path's extension implies (.obj .ply .off .txt/.xy .svg .npy .pc2 .mdd .glb .usda .vtu .msh,
/// in any case), or the fallback when it has none of ours.
FrameFormat frame_format_from_path(const std::string& path, FrameFormat fallback);
/// The file extension of a format, without the dot ("txt" for polygon, "svg" for svg); parse_frame_format reads it
/// back.
const char* extension_of(FrameFormat format);
/// Whether the format is one file holding every frame (npy, pc2, mdd, glb, usda) rather than a file per frame.
bool is_single_file(FrameFormat format);
/// Whether the format can carry per-vertex normals (obj: vn lines, ply: nx ny nz, glb: NORMAL attributes).
bool carries_normals(FrameFormat format);

/// Where frames go. `output` is a directory (frames named <stem>.0001.<ext> inside it), a printf pattern with
/// one %d conversion (name.%04d.obj), a file name whose extension is ours (name.obj -> name.0001.obj,
/// name.npy -> one file), as documented in README; with a single-file format a directory gives DIR/<stem>.<ext>. A
/// format that contradicts the output's extension (x.obj with ply) is a usage error.
struct OutputSpec {
  FrameFormat format = FrameFormat::obj;
  std::string pattern;  ///< printf pattern with one integer conversion, or the single file's path
  /// The global (0-based) frame of each frame the writer receives, in increasing order: sequence files are named
  /// by it, and single files record it as the frame's time. Empty: the writer's frames are 0, 1, 2, ...
  std::vector<int> frames;
  bool normals = false;  ///< write the blocks' normals (the format must carry them, and every block must have them)
  double fps = 24.0;     ///< frames per second of the animation formats' clocks
  /// Asked before each frame file and each block of a single file: true stops the writer with StopRequested
  /// (e.g. after SIGINT), keeping the frame files already complete.
  std::function<bool()> stop;
  /// A key naming the run (its inputs and options) makes a PC2, NPY or MDD output resumable: the file is written as
  /// <pattern>.partial, with the key in <pattern>.partial.key, and a writer that ends without finish() keeps both,
  /// so that a later run with the same key can continue it. Other formats ignore it.
  std::string resume_key;
  /// Frames of the run already complete in <pattern>.partial (from find_resumable) that the writer keeps: its first
  /// block then starts at this frame. 0: the file starts anew.
  int resume_frames = 0;
  Precision resume_precision = Precision::f32;  ///< of the blocks (NPY's header records it)
  /// The folder that holds the frames when the output named one (created by create_output_folder), else "".
  std::string folder;
  /// Set by shard_spec (shard.hpp): a single-file format's writer then writes a shard file at `pattern` that
  /// merge_shards joins with the others; a sequence's shard (index and count only) writes its frames as usual and
  /// claims only its part of the folder. count 0: not a shard.
  struct Shard {
    int index = 0, count = 0;     ///< 1-based index of count
    std::string key;              ///< names the run: merge_shards joins only shards of one key
    int n_total = 0;              ///< frames of the whole run
    std::vector<int> run_frames;  ///< the run's selection (global, 0-based, increasing)
    int first = 0;                ///< where the shard's frames start in run_frames
  } shard;
};

/// Whether `format` can be resumed from a .partial file (frames at fixed offsets after a fixed header).
bool is_resumable(FrameFormat format);

/// What a resumable output's <pattern>.partial holds for a writer of n_frames frames of `topology` in `precision`:
/// found (the file exists), the complete frames in it, and why it cannot be continued ("" if it can): another
/// run's key, another frame count, vertex count or precision, a damaged header.
struct ResumeState {
  bool found = false;
  int frames = 0;
  std::string problem;
  std::uint64_t header_bytes = 0;  ///< where frame 0 starts in the file
  std::uint64_t frame_bytes = 0;   ///< bytes of one frame
};
ResumeState find_resumable(const OutputSpec& spec, const Shape& topology, int n_frames, Precision precision);

/// Thrown by a FrameWriter whose OutputSpec::stop said true.
class StopRequested : public Error {
 public:
  StopRequested() : Error(Exit::software, "the writer was asked to stop") {}
};
/// n_frames is the whole run's frame count (it sets the digits of sequence file numbers). A folder output is
/// created unless create_folder is false (to name the files before any work).
OutputSpec make_output_spec(const std::string& output, const std::string& format_name, const std::string& stem,
                            const Shape& first_shape, int n_frames, bool create_folder = true);

/// Creates spec.folder (and its parents) if it names one; Error(cant_create) if it cannot be made a directory.
void create_output_folder(const OutputSpec& spec);

/// The path of global frame `frame` (0-based; files are numbered from 1) of a sequence of n_frames: padding of
/// 4 digits, wider when n_frames > 9999, when the pattern is the default one. A single file's path otherwise.
std::string frame_path(const OutputSpec& spec, int frame);

/// The frames of `selection` (global, 0-based, increasing) whose output is not already complete: for a sequence,
/// those whose file does not exist (a file only ever appears under its name complete); for a single-file format,
/// all of them unless the file exists (then none).
std::vector<int> frames_not_written(const OutputSpec& spec, const std::vector<int>& selection);

/// A `--frames` selection: comma-separated items, each N, A-B or A-B:S (every S-th frame from A up to B), with
/// 1-based frame numbers in [1, n_frames] and A <= B, S >= 1; spaces around items are allowed. The result is
/// the union of the items as 0-based frames, increasing, without repeats. Throws Error(usage) naming the bad
/// item. An empty text selects every frame.
std::vector<int> parse_frame_selection(const std::string& text, int n_frames);

/// Writes blocks of frames as they arrive: contiguous, in increasing order, matching the topology (Error(software)
/// otherwise); block frame k is global frame spec.frames[k] (or k). Each file is written under a temporary name
/// (<name>.part) and renamed by finish(), so an interrupted run never leaves a file that looks finished; finish()
/// renames the complete frames of a sequence and then throws Error(io) if frames are missing (a single file is kept
/// only whole). Frames keep shapes[0]'s faces.
/// OBJ/OFF/TXT write %.9g (float) or %.17g (double); PLY is binary little-endian; NPY is one file of
/// shape (#frames, #V, dim), '<f4' or '<f8', that numpy.load reads. PC2, MDD, GLB and USDA hold float32 whatever
/// the blocks' precision; GLB streams its binary chunk, keeping frame 0 (the targets are the frames less it),
/// refuses a file past 4 GiB (Error(usage), before any frame) and warns on stderr past kGlbFrameWarning frames.
/// With spec.normals, OBJ writes "vn" lines and "f a//a b//b c//c", PLY nx ny nz after x y z, GLB a NORMAL
/// attribute on the mesh and on every morph target.
constexpr int kGlbFrameWarning = 200;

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

/// A FrameWriter on a background thread, so that frames are computed while earlier ones are written. write()
/// copies the block into free slots of a queue of queue_blocks slots (waiting while every slot is full) and
/// returns; the thread writes the slots in order. A block of more than slot_bytes is queued in pieces of whole
/// frames of at most slot_bytes (one frame at least), so frame memory beyond the producer's own block is at most
/// queue_blocks x min(block, max(slot_bytes, one frame)), whatever the frame count (GLB excepted: FrameWriter keeps
/// its frames until finish()). The first error of the thread (FrameWriter's, as it would have thrown it) is
/// rethrown by the next write() or by finish(), and by every call after it. finish() waits for the queue to drain,
/// then renames as FrameWriter does. Destroyed without finish() (e.g. while an exception from the producer
/// unwinds), it drops what is queued, stops and joins the thread and renames nothing: the .part files are
/// removed. Not thread-safe itself: one producer.
class AsyncFrameWriter {
 public:
  static constexpr int kDefaultQueueBlocks = 2;
  /// As large as a device block of frames (kMaxBlockBytes): larger slots only hold more memory.
  static constexpr std::size_t kDefaultSlotBytes = std::size_t(16) << 20;
  /// Opens the FrameWriter here (so its errors are thrown here) and starts the thread; queue_blocks >= 1.
  AsyncFrameWriter(OutputSpec spec, const Shape& topology, int n_frames, int queue_blocks = kDefaultQueueBlocks,
                   std::size_t slot_bytes = kDefaultSlotBytes);
  ~AsyncFrameWriter();
  AsyncFrameWriter(const AsyncFrameWriter&) = delete;
  AsyncFrameWriter& operator=(const AsyncFrameWriter&) = delete;

  void write(const FrameBlock& block);
  std::vector<std::string> finish();
  /// The bytes the queue's slots hold now (they grow to the largest piece seen and are reused); the producer's call.
  std::size_t queue_bytes() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Creates an empty file under a temporary name of `final_path` unique to this run and process
/// (<final_path>.part-<pid>-<random>, created exclusively) and returns that name, for a file that is written there
/// and then renamed to final_path once complete. Throws Error(cant_create) with the system's reason.
std::string create_temporary(const std::string& final_path);

/// Frames read back from a PC2, MDD, USDA, GLB (read with tinygltf) or NPY file, chosen by the extension.
/// Malformed or truncated files throw Error(data) naming the file and the byte offset (or line) and what was
/// expected; a missing one Error(no_input).
struct FrameData {
  int n_frames = 0;
  int n_vertices = 0;
  int dim = 3;
  std::vector<double> positions;  ///< #frames by #V by dim
  std::vector<double> normals;    ///< #frames by #V by 3 (GLB with normals), else empty
  /// One per frame: PC2 start + k / rate, MDD's times (seconds), USDA's time codes, GLB's keyframe times
  /// (seconds); NPY: 0, 1, 2, ...
  std::vector<double> times;
  Eigen::MatrixXi faces;  ///< #F by 3 for USDA and GLB (0 rows otherwise)
  double rate = 0.0;      ///< PC2's sample rate, USDA's timeCodesPerSecond; 0 otherwise
};
FrameData read_frames(const std::string& path);
FrameData read_pc2(const std::string& path);
FrameData read_mdd(const std::string& path);
FrameData read_usda(const std::string& path);
FrameData read_glb(const std::string& path);
FrameData read_npy(const std::string& path);

}  // namespace morphcl
