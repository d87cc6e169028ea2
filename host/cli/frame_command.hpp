#pragma once
// What every frame-producing command shares: the device and output options, the choice of frames before any work
// (--frames, --no-overwrite, --resume), and the writing of the frames a method produces, with --check, --preview,
// progress, a refusal of frames that are not finite, and a stop at a block boundary on SIGINT or SIGTERM.
#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <csignal>
#include <functional>
#include <future>
#include <string>
#include <vector>

#include "morphcl/frames.hpp"
#include "morphcl/io/io.hpp"
#include "morphcl/methods/intrinsic.hpp"
#include "morphcl/runtime/backend.hpp"
#include "morphcl/shape.hpp"

namespace morphcl::cli {

/// Whole numbers in decimal only (CLI11 would also take 0x10 as 16 and 1e3 as 1000).
extern const CLI::Validator kDecimal;
/// A finite number > 0, said in words (CLI::PositiveNumber names the whole double range in its message).
extern const CLI::Validator kPositive;
/// A whole number >= 0 in decimal digits.
extern const CLI::Validator kNonNegative;

/// SIGINT and SIGTERM ask the run to stop at the next block boundary; a second one ends it at once.
void install_stop_handlers();

/// Whether SIGINT or SIGTERM has arrived since install_stop_handlers(), and which (SIGINT when none).
bool stop_requested();
int stop_signal();

/// Thrown at a block boundary after SIGINT or SIGTERM; main() exits with 128 + signal.
struct Interrupted {
  int signal;
};

/// The options of every command that opens a device.
struct Common {
  std::string device;
  std::string precision = "float";
  bool quiet = false;
  /// The command line less what does not change the frames (-q, --progress, --resume, --no-overwrite), and the
  /// device in force: with the inputs' bytes, the key of a resumable output (set by set_run_key).
  std::string run_key;
  /// "I/N" in a rank of an MPI run of N ranks (I = rank + 1), which then makes shard I of N; "" otherwise.
  std::string rank_shard;
};
void add_common(CLI::App& app, Common& common);
/// Sets common.run_key from the command line and $MORPHCL_DEVICE.
void set_run_key(Common& common, int argc, char** argv);
Backend open_backend(const Common& common);

/// The run's backend, opened on a thread of its own with the programs the run will use built there (files of
/// kernels/, default options), while the command reads its inputs and plans: OpenCL's first use in a process
/// costs 0.1-0.3 s on PoCL (loading the compiler's libraries, preprocessing each program to find it in the cache).
/// get() waits for it and throws what opening threw.
class PendingBackend {
 public:
  PendingBackend(const Common& common, std::vector<std::string> programs);
  Backend get();

 private:
  std::future<Backend> future_;
};

/// The output options of a frame-producing command.
struct OutputArgs {
  std::string output = "morphcl-out", format;
  bool check = false;
  std::string frames;  ///< --frames selection ("" = every frame)
  std::string shard;   ///< --shard I/N ("" = the whole selection)
  bool normals = false, no_overwrite = false, resume = false;
  double fps = 24.0;
  std::string preview, progress = "auto";
  int preview_frames = 8;
  CLI::Option* frames_option = nullptr;  ///< to tell --frames '' from no --frames
};
void add_output(CLI::App& app, OutputArgs& out);

/// The frames of a run, decided before any work by select_frames and passed to write_frames.
struct FrameRun {
  int n_total = 0;            ///< frames of the whole run
  std::vector<int> selected;  ///< the writer's frames (global, 0-based, increasing): --frames less those written
  /// The frames the method computes, in order: `selected` less the first spec.resume_frames (already in the
  /// .partial file of a resumed run).
  std::vector<int> compute;
  /// Where the frames go (its folder not yet created), with the resume key of a resumable single file.
  OutputSpec spec;
};

/// The frames to compute, out of a run of n_total: --frames (all by default), with --shard I/N its I-th part (a
/// single file then writes its shard file), less those already written with
/// --no-overwrite or in a .partial file with --resume. Refuses, before any work, an output that is one of `inputs`,
/// "-o -" and an empty --frames. Every frame is a function of the inputs and its own t alone, so runs can fill a
/// sequence apart.
FrameRun select_frames(const OutputArgs& out, const Shape& topology, int n_total, const Common& common,
                       const std::vector<std::string>& inputs);

/// What a rank of an MPI run is writing, for rank 0's closing step (set by select_frames): the single file its
/// ranks' shard files are merged into ("" for a sequence) and the frames of the whole selection.
struct RankRun {
  std::string single_file;
  int n_frames = 0;
};
const RankRun& rank_run();

/// Says that every selected frame is already written; the exit code (0).
int nothing_to_write(const Common& common);

/// The reference frames [first, first + count) of the frames being computed, row-major like FrameBlock values.
using Reference = std::function<std::vector<double>(int first, int count)>;

/// Writes the frames `produce` hands to its sink (frame k of the sink is run.compute[k]); with --check compares
/// every block with `reference` to check_tolerance (0: the precision's default). Blocks with a value that is not
/// finite are refused (exit 70 naming the frame), and SIGINT or SIGTERM stop the run at the next block boundary
/// with every complete frame kept. Returns the exit code.
int write_frames(const Backend& backend, const Shape& topology, const FrameRun& run, const OutputArgs& args,
                 const Common& common, const std::function<void(const FrameSink&)>& produce, const Reference& reference,
                 double check_tolerance = 0);

/// Reads the shapes (as many at the same time as the host has threads: read_shapes) and checks that they correspond.
std::vector<Shape> read_corresponding(const std::vector<std::string>& inputs);
/// Refuses coordinates beyond the range of the backend's precision, before any work.
void check_precision_range(const std::vector<Shape>& shapes, const Backend& backend);
/// --anchor centroid | vertex:K with 0 <= K < n_vertices.
void parse_anchor(const std::string& spec, int n_vertices, Anchor& anchor, int& anchor_vertex);

/// The rows of m (or entries of v) at `selection`, in order.
Eigen::MatrixXd pick_rows(const Eigen::MatrixXd& m, const std::vector<int>& selection);
std::vector<double> pick(const std::vector<double>& v, const std::vector<int>& selection);

/// A subcommand and what runs it once the command line is parsed.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
  bool makes_frames = false;  ///< a method's command: under mpirun, each rank makes its part of the frames
};

Command add_linear_command(CLI::App& app, Common& common);
Command add_affine_command(CLI::App& app, Common& common);
Command add_intrinsic_command(CLI::App& app, Common& common);
Command add_differential_command(CLI::App& app, Common& common);
Command add_arap_command(CLI::App& app, Common& common);
/// morphcl merge OUT [SHARDS...]: joins the shard files of a single-file output (merge_command.cpp).
Command add_merge_command(CLI::App& app, Common& common);

}  // namespace morphcl::cli
