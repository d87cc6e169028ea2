// The morphcl command line.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cfloat>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <iostream>
#include <optional>
#include <set>
#include <type_traits>
#include <utility>

#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include "morphcl/affine_frames.hpp"
#include "morphcl/arap.hpp"
#include "morphcl/backend.hpp"
#include "morphcl/blend.hpp"
#include "morphcl/check.hpp"
#include "morphcl/demo.hpp"
#include "morphcl/differential.hpp"
#include "morphcl/intrinsic.hpp"
#include "morphcl/io.hpp"
#include "morphcl/normals.hpp"
#include "figure.hpp"
#include "info_cli.hpp"
#include "morphcl/preview.hpp"
#include "preview_cli.hpp"
#include "progress.hpp"

namespace {

using namespace morphcl;

// SIGINT and SIGTERM ask the run to stop at the next block boundary; a second one ends it at once (the handler
// puts the default action back).
volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_stop_signal(int signal) {
  g_signal = signal;
  std::signal(signal, SIG_DFL);
}

/// Thrown at a block boundary after SIGINT or SIGTERM.
struct Interrupted {
  int signal;
};

const char* signal_name(int signal) { return signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : "a signal"; }

// Whole numbers in decimal only (CLI11 would also take 0x10 as 16 and 1e3 as 1000).
const CLI::Validator kDecimal(
    [](std::string& text) -> std::string {
      const std::size_t start = !text.empty() && (text[0] == '-' || text[0] == '+') ? 1 : 0;
      if (text.size() == start || text.find_first_not_of("0123456789", start) != std::string::npos)
        return "'" + text + "' is not a whole number in decimal digits";
      return "";
    },
    "INT", "decimal");

// A number > 0, said in words (CLI::PositiveNumber names the whole double range in its message).
const CLI::Validator kPositive(
    [](std::string& text) -> std::string {
      double value = 0;
      std::size_t used = 0;
      try {
        value = std::stod(text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != text.size() || text.empty()) return "'" + text + "' is not a number";
      if (!(value > 0) || !std::isfinite(value)) return "'" + text + "' must be a finite number greater than 0";
      return "";
    },
    "POSITIVE", "positive");

const CLI::Validator kNonNegative(
    [](std::string& text) -> std::string {
      if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos)
        return "'" + text + "' must be a whole number >= 0 in decimal digits";
      return "";
    },
    "UINT", "non-negative");

struct Common {
  std::string device;
  std::string precision = "float";
  bool quiet = false;
  /// The command line less what does not change the frames (-q, --progress, --resume, --no-overwrite), and the
  /// device in force: with the inputs' bytes, the key of a resumable output.
  std::string run_key;
};

/// 64-bit FNV-1a of `text` (continuing from `hash`).
std::uint64_t fnv1a(const std::string& text, std::uint64_t hash = 14695981039346656037ull) {
  for (const unsigned char c : text) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  return hash;
}

void add_common(CLI::App& app, Common& common) {
  app.add_option("--device", common.device,
                 "P:D, part of a device name, cpu, gpu, or reference (the Eigen path, no OpenCL); "
                 "default: $MORPHCL_DEVICE, else the first GPU, else the first CPU device");
  app.add_option("--precision", common.precision, "float (default) or double (devices with fp64)")
      ->check(CLI::IsMember({"float", "double"}));
  app.add_flag("-q,--quiet", common.quiet, "print nothing but errors");
}

Backend open_backend(const Common& common) {
  const Precision precision = common.precision == "double" ? Precision::f64 : Precision::f32;
  return Backend::open(device_spec(common.device), precision);
}

int run_devices() {
  const auto devices = list_devices();
  std::printf("%-5s %-12s %-6s %4s %10s %5s  %s\n", "index", "platform", "type", "CUs", "memory", "fp64", "name");
  for (const auto& d : devices) {
    std::printf("%-5s %-12.12s %-6s %4u %7.1f GiB %5s  %s\n", d.index().c_str(), d.platform_name.c_str(),
                d.type.c_str(), d.compute_units, static_cast<double>(d.global_mem_bytes) / (1u << 30),
                d.fp64 ? "yes" : "no", d.name.c_str());
  }
  return 0;
}

struct OutputArgs {
  std::string output = "morphcl-out", format;
  bool check = false;
  std::string frames;  ///< --frames selection ("" = every frame)
  bool normals = false, no_overwrite = false, resume = false;
  double fps = 24.0;
  /// The frames to compute (global, 0-based), set by select_frames and read by write_frames; unset for a command
  /// that computes every frame.
  mutable std::optional<std::vector<int>> selected;
  std::string preview, progress = "auto";
  int preview_frames = 8;
  CLI::Option* frames_option = nullptr;  ///< to tell --frames '' from no --frames
  /// Set by select_frames for a resumable single file: its key, and the frames already in its .partial file.
  mutable std::string resume_key;
  mutable int resume_frames = 0;
};

void add_output(CLI::App& app, OutputArgs& out) {
  app.add_option("-o,--output", out.output,
                 "a folder, a pattern (name.%04d.obj), name.obj (-> name.0001.obj ...) or name.npy");
  app.add_option("--format", out.format,
                 "obj, ply, off, txt, svg (sequences), npy, pc2, mdd, glb, usda (one file) (default: from -o, else the "
                 "input's)");
  out.frames_option = app.add_option("--frames", out.frames,
                 "frames to write, 1-based: comma-separated N, A-B or A-B:S (every S-th), e.g. 1-100,120-200:2 "
                 "(default: all)");
  app.add_flag("--normals", out.normals, "also write per-frame vertex normals (obj, ply, glb)");
  app.add_flag("--no-overwrite", out.no_overwrite, "skip frames whose file is already complete");
  app.add_flag("--resume", out.resume,
               "continue an interrupted run: a pc2, npy or mdd file from its .partial file (same inputs and "
               "options), a sequence as --no-overwrite");
  app.add_option("--fps", out.fps, "frames per second of pc2/mdd/glb/usda clocks (default 24)")->check(kPositive);
  app.add_flag("--check", out.check, "compare with the Eigen reference; exit 70 past the tolerance");
  app.add_option("--preview", out.preview, "also write a contact sheet of chosen frames to FILE.png");
  app.add_option("--preview-frames", out.preview_frames,
                 "frames in the preview: up to K evenly spaced, first and last included (default 8)")
      ->check(kDecimal)
      ->check(CLI::Range(1, 1000));
  app.add_option("--progress", out.progress,
                 "auto (a bar on a terminal, else a line every 2 s), bar, plain, json (one object per line) or none")
      ->check(CLI::IsMember({"auto", "bar", "plain", "json", "none"}));
}

using Reference = std::function<std::vector<double>(int first, int count)>;

// The frames to compute, out of a run of n_total: --frames (all by default), less those already written with
// --no-overwrite. Every frame is a function of the inputs and its own t alone, so runs can fill a sequence apart.
// The device and inode of every input that exists, so that an output can be told apart from them whatever its
// name (links included).
std::set<std::pair<dev_t, ino_t>> file_ids(const std::vector<std::string>& paths) {
  std::set<std::pair<dev_t, ino_t>> ids;
  for (const auto& path : paths) {
    struct stat info {};
    if (!path.empty() && stat(path.c_str(), &info) == 0) ids.insert({info.st_dev, info.st_ino});
  }
  return ids;
}

// Usage errors found before any work: an output that is an input, "-o -", an empty --frames.
void check_outputs(const OutputArgs& out, const Shape& topology, int n_total, const std::vector<int>& selection,
                   const std::vector<std::string>& inputs) {
  const auto ids = file_ids(inputs);
  const OutputSpec spec = make_output_spec(out.output, out.format, "frame", topology, n_total, false);
  const auto refuse_if_input = [&](const std::string& path) {
    struct stat info {};
    if (stat(path.c_str(), &info) == 0 && ids.count({info.st_dev, info.st_ino}))
      throw Error(Exit::usage, "the output " + path + " is one of the inputs: it would be overwritten; write the "
                               "frames elsewhere (-o)");
  };
  if (is_single_file(spec.format)) {
    refuse_if_input(spec.pattern);
  } else {
    for (const int frame : selection) refuse_if_input(frame_path(spec, frame));
  }
  if (!out.preview.empty()) refuse_if_input(out.preview);
}

std::vector<int> select_frames(const OutputArgs& out, const Shape& topology, int n_total, const Common& common,
                               const std::vector<std::string>& inputs) {
  if (out.output == "-")
    throw Error(Exit::usage, "-o -: frames cannot go to standard output; give a folder, a pattern or a file name");
  if (out.frames_option && out.frames_option->count() > 0 && out.frames.find_first_not_of(" \t") == std::string::npos)
    throw Error(Exit::usage, "--frames '" + out.frames + "': no frames selected; give items like 7, 1-100 or "
                             "1-100:2 (leave --frames out for every frame)");
  std::vector<int> selection = parse_frame_selection(out.frames, n_total);
  check_outputs(out, topology, n_total, selection, inputs);
  OutputSpec spec = make_output_spec(out.output, out.format, "frame", topology, n_total, false);
  if (is_single_file(spec.format) && is_resumable(spec.format)) {
    // The key of this run: its options, its device, and every input's bytes.
    std::uint64_t key = fnv1a(common.run_key);
    for (const auto& path : inputs) {
      if (path.empty()) continue;
      std::ifstream in(path, std::ios::binary);
      key = fnv1a(path + "\n" + std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()), key);
    }
    char text[32];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(key));
    out.resume_key = text;
    spec.resume_key = text;
    const bool f64 = common.precision == "double" || is_reference(device_spec(common.device));
    const ResumeState found =
        find_resumable(spec, topology, static_cast<int>(selection.size()), f64 ? Precision::f64 : Precision::f32);
    if (out.resume) {
      if (!out.preview.empty())
        throw Error(Exit::usage, "--resume with --preview: the preview needs every frame; make it in a run of its own");
      if (found.found && !found.problem.empty())
        throw Error(Exit::data, "--resume: " + spec.pattern + ".partial cannot be continued: " + found.problem +
                                    "; run without --resume to start over");
      out.resume_frames = found.frames;
      if (!common.quiet)
        std::fprintf(stderr, found.found ? "morphcl: --resume: %d of %zu frames are in %s.partial; continuing\n"
                                         : "morphcl: --resume: %d of %zu frames: no %s.partial to continue; "
                                           "starting from the first frame\n",
                     found.frames, selection.size(), spec.pattern.c_str());
      out.selected = selection;
      return std::vector<int>(selection.begin() + found.frames, selection.end());
    }
    if (found.found && !common.quiet)
      std::fprintf(stderr, "morphcl: note: %s.partial, left by an interrupted run, is replaced (--resume continues "
                           "it instead)\n", spec.pattern.c_str());
  } else if (out.resume && is_single_file(spec.format)) {
    throw Error(Exit::usage, std::string("--resume: ") + extension_of(spec.format) +
                                 " files are assembled whole at the end and cannot be continued; pc2, npy and mdd "
                                 "can");
  }
  if (out.no_overwrite || out.resume) {
    const std::size_t before = selection.size();
    selection = frames_not_written(spec, selection);
    if (!common.quiet && selection.size() < before)
      std::fprintf(stderr, "morphcl: --no-overwrite: %zu of %zu frames are already written\n", before - selection.size(),
                   before);
  }
  out.selected = selection;
  return selection;
}

int nothing_to_write(const Common& common) {
  if (!common.quiet) std::fprintf(stderr, "morphcl: every selected frame is already written; nothing to do\n");
  return 0;
}

/// The rows of m (or entries of v) at `selection`, in order.
Eigen::MatrixXd pick_rows(const Eigen::MatrixXd& m, const std::vector<int>& selection) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(selection.size()), m.cols());
  for (std::size_t k = 0; k < selection.size(); ++k) out.row(static_cast<Eigen::Index>(k)) = m.row(selection[k]);
  return out;
}
std::vector<double> pick(const std::vector<double>& v, const std::vector<int>& selection) {
  std::vector<double> out;
  for (const int k : selection) out.push_back(v[static_cast<std::size_t>(k)]);
  return out;
}

/// This process's peak resident memory so far, in MiB (Linux reports ru_maxrss in KiB).
double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

// The first value of `block` that is not finite, as "frame K (vertex i, coordinate c) is X", or "" if all are.
template <typename Real>
std::string first_non_finite(const Real* values, const FrameBlock& block, const std::vector<int>* selection) {
  const std::size_t per_frame = block.values_per_frame();
  const std::size_t n = static_cast<std::size_t>(block.n_frames) * per_frame;
  std::size_t bad = n;
  // A value is Inf or NaN exactly when its exponent bits are all set: one pass of integer tests that the compiler
  // vectorises (a few percent of writing the block), then a search only on failure.
  using Bits = std::conditional_t<sizeof(Real) == 4, std::uint32_t, std::uint64_t>;
  constexpr Bits exponent = sizeof(Real) == 4 ? Bits(0x7f800000u) : Bits(0x7ff0000000000000ull);
  Bits any = 0;
  for (std::size_t k = 0; k < n; ++k) {
    Bits b;
    std::memcpy(&b, values + k, sizeof b);
    any |= static_cast<Bits>((b & exponent) == exponent);
  }
  if (!any) return "";
  for (std::size_t k = 0; k < n && bad == n; ++k)
    if (!std::isfinite(values[k])) bad = k;
  if (bad == n) return "";
  const int local = block.first_frame + static_cast<int>(bad / per_frame);
  const int frame = selection ? (*selection)[static_cast<std::size_t>(local)] : local;
  const std::size_t within = bad % per_frame;
  char text[160];
  std::snprintf(text, sizeof text, "frame %d (vertex %zu, coordinate %zu) is %g", frame + 1, within / block.dim,
                within % block.dim, static_cast<double>(values[bad]));
  return text;
}

// Coordinates beyond the range of the chosen precision are refused before any work.
void check_precision_range(const std::vector<Shape>& shapes, const Backend& backend) {
  if (backend.is_reference() || backend.precision == Precision::f64) return;
  for (const Shape& shape : shapes) {
    Eigen::Index i = 0, c = 0;
    const double largest = shape.V.size() ? shape.V.cwiseAbs().maxCoeff(&i, &c) : 0.0;
    if (largest > static_cast<double>(FLT_MAX)) {
      char value[40];
      std::snprintf(value, sizeof value, "%.6g", shape.V(i, c));
      throw Error(Exit::data, shape.source + ": vertex " + std::to_string(i + 1) + " has the coordinate " + value +
                                  ", beyond the range of float (about 3.4e38): use --precision double");
    }
  }
}

// After SIGINT or SIGTERM: lets the writer end (a sequence keeps its complete frames, a single file is dropped),
// says what was kept, and throws Interrupted.
[[noreturn]] void stopped_by_signal(AsyncFrameWriter& writer, const OutputSpec& spec, int n_frames,
                                    const std::vector<int>* selection) {
  const int signal = g_signal ? static_cast<int>(g_signal) : SIGINT;
  try {
    writer.finish();
  } catch (const std::exception&) {
  }
  std::string kept;
  if (is_single_file(spec.format) && !spec.resume_key.empty()) {
    kept = "the frames that were complete are kept in " + spec.pattern + ".partial (of " + std::to_string(n_frames) +
           "); the same command with --resume continues it";
  } else if (is_single_file(spec.format)) {
    kept = "nothing was kept: " + spec.pattern + " is written whole or not at all";
  } else {
    std::vector<int> all;
    if (selection) {
      all = *selection;
    } else {
      for (int k = 0; k < n_frames; ++k) all.push_back(k);
    }
    const std::size_t done = all.size() - frames_not_written(spec, all).size();
    kept = "kept the " + std::to_string(done) + " of " + std::to_string(all.size()) +
           " frames that were complete; the same command with --no-overwrite writes the rest";
  }
  std::fprintf(stderr, "morphcl: stopped by %s: %s\n", signal_name(signal), kept.c_str());
  throw Interrupted{signal};
}

// Writes the frames `produce` hands to its sink; with --check compares every block with `reference`. Blocks with
// a value that is not finite are refused (exit 70 naming the frame), and SIGINT or SIGTERM stop the run at the next
// block boundary with every complete frame kept.
int write_frames(const Backend& backend, const Shape& topology, int n_frames, const OutputArgs& args,
                 const Common& common, const std::function<void(const FrameSink&)>& produce, const Reference& reference,
                 double check_tolerance = 0) {
  // n_frames is the whole run's; the writer gets the selected frames, named by their place in the whole run.
  if (!args.selected && (!args.frames.empty() || args.no_overwrite))
    throw Error(Exit::usage, "--frames and --no-overwrite are not available for this command");
  OutputSpec spec = make_output_spec(args.output, args.format, "frame", topology, n_frames);
  if (args.selected) spec.frames = *args.selected;
  spec.normals = args.normals;
  spec.fps = args.fps;
  spec.stop = [] { return g_signal != 0; };
  spec.resume_key = args.resume_key;
  spec.resume_frames = args.resume_frames;
  spec.resume_precision = backend.is_reference() ? Precision::f64 : backend.precision;
  const int resumed = args.resume_frames;  // the method's frame k is the writer's frame resumed + k
  if (args.selected) n_frames = static_cast<int>(args.selected->size());
  // Written on a thread while the next blocks are computed; the queue holds at most 2 x 16 MiB of frames.
  AsyncFrameWriter writer(spec, topology, n_frames);
  std::optional<FrameNormals> normals;
  if (args.normals) normals.emplace(backend, topology.F, topology.n_vertices());
  Discrepancy discrepancy;
  // Only the preview's frames are copied, and only when a preview is asked for.
  std::optional<PreviewCapture> preview;
  if (!args.preview.empty()) preview.emplace(preview_frame_indices(n_frames, args.preview_frames));
  Progress progress(common.quiet ? ProgressMode::none : parse_progress_mode(args.progress, isatty(STDERR_FILENO) == 1),
                    n_frames, [](const std::string& text) { std::fputs(text.c_str(), stderr); }, {},
                    args.progress != "auto");
  const auto start = std::chrono::steady_clock::now();
  const std::vector<int>* selection = args.selected ? &*args.selected : nullptr;
  std::vector<std::string> paths;
  try {
    produce([&](const FrameBlock& computed) {
      FrameBlock block = computed;
      block.first_frame += resumed;
      const std::string bad = block.f32 ? first_non_finite(block.f32, block, selection)
                                        : first_non_finite(block.f64, block, selection);
      if (!bad.empty())
        throw Error(Exit::software, bad + ": the method's arithmetic overflowed or failed on these inputs; that "
                                          "frame and the ones after it were not written");
      writer.write(normals ? normals->add_normals(block) : block);
      if (preview) (*preview)(block);
      if (args.check) discrepancy.merge(compare(computed, reference(computed.first_frame, computed.n_frames).data()));
      progress.update(block.first_frame + block.n_frames);
      if (g_signal) throw Interrupted{g_signal};
    });
    paths = writer.finish();
  } catch (const Interrupted&) {
    stopped_by_signal(writer, spec, n_frames, selection);
  } catch (const StopRequested&) {
    stopped_by_signal(writer, spec, n_frames, selection);
  }
  progress.finish();
  if (preview) {
    // Labelled by their numbers in the whole run, also when --frames selects some.
    std::vector<int> numbers = preview->indices();
    if (args.selected)
      for (int& f : numbers) f = (*args.selected)[static_cast<std::size_t>(f)];
    write_cli_preview(args.preview, topology, numbers, preview->frames());
    paths.push_back(args.preview);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const auto& p : paths) std::printf("%s\n", p.c_str());
  if (!common.quiet)
    std::fprintf(stderr, "morphcl: %d frames of %d vertices on %s in %.3f s, peak RSS %.0f MiB\n", n_frames,
                 topology.n_vertices(), backend.describe().c_str(), seconds, peak_rss_mib());
  if (args.check) {
    const double tol = check_tolerance > 0        ? check_tolerance
                       : backend.is_reference() ? kDoubleTolerance
                                                : tolerance(backend.precision);
    const bool ok = discrepancy.within(tol);
    std::fprintf(stderr, "morphcl: check against the reference: %s; tolerance %.1e: %s\n",
                 discrepancy.describe().c_str(), tol, ok ? "ok" : "FAILED");
    if (!ok) return static_cast<int>(Exit::software);
  }
  return 0;
}

std::vector<Shape> read_corresponding(const std::vector<std::string>& inputs) {
  std::vector<Shape> shapes;
  for (const auto& path : inputs) shapes.push_back(read_shape(path));
  check_correspondence(shapes);
  return shapes;
}

struct LinearArgs {
  std::vector<std::string> inputs;
  int n_frames = 0;
  std::string weights, mask;
  OutputArgs out;
};

int run_linear(const LinearArgs& args, const Common& common) {
  const auto shapes = read_corresponding(args.inputs);
  BlendProblem problem;
  for (const auto& s : shapes) problem.shapes.push_back(s.V);
  if (!args.weights.empty()) {
    if (args.n_frames != 0) throw Error(Exit::usage, "give either -n/--count or --weights, not both");
    problem.weights = read_weights(args.weights, static_cast<int>(shapes.size()));
    for (Eigen::Index f = 0; f < problem.weights.rows(); ++f)
      if (std::abs(problem.weights.row(f).sum() - 1.0) > 1e-6 && !common.quiet) {
        std::fprintf(stderr,
                     "morphcl: note: %s: frame %ld's weights sum to %.6g, not 1: eq. 4.1 is applied as written, so "
                     "the shape is scaled about the origin\n",
                     args.weights.c_str(), static_cast<long>(f + 1), problem.weights.row(f).sum());
        break;
      }
  } else {
    if (shapes.size() != 2)
      throw Error(Exit::usage, "blending " + std::to_string(shapes.size()) +
                                   " shapes needs --weights FILE (one row per frame, one column per shape)");
    if (args.n_frames < 1) throw Error(Exit::usage, "-n/--count N (N >= 1) or --weights FILE is required");
    problem.weights = two_shape_weights(args.n_frames);
  }
  const int n_total = static_cast<int>(problem.weights.rows());
  std::vector<std::string> inputs = args.inputs;
  inputs.push_back(args.weights);
  inputs.push_back(args.mask);
  const auto selection = select_frames(args.out, shapes[0], n_total, common, inputs);
  if (selection.empty()) return nothing_to_write(common);
  problem.weights = pick_rows(problem.weights, selection);
  if (!args.mask.empty()) problem.mask = read_mask(args.mask, shapes[0].n_vertices());
  validate(problem);

  const Backend backend = open_backend(common);
  check_precision_range(shapes, backend);
  // A frame's coordinates are at most sum_k |w_fk| max|V_k|: where that overflows the precision, so may the frame.
  double largest = 0;
  for (const auto& shape : shapes) largest = std::max(largest, shape.V.size() ? shape.V.cwiseAbs().maxCoeff() : 0.0);
  const double limit = backend.precision == Precision::f32 && !backend.is_reference() ? FLT_MAX : DBL_MAX;
  for (Eigen::Index f = 0; f < problem.weights.rows(); ++f) {
    const double bound = problem.weights.row(f).cwiseAbs().sum() * largest;
    if (!(bound <= limit))
      throw Error(Exit::data, (args.weights.empty() ? std::string("the weights") : args.weights) + ": frame " +
                                  std::to_string(selection[static_cast<std::size_t>(f)] + 1) +
                                  "'s weights (absolute sum " + std::to_string(problem.weights.row(f).cwiseAbs().sum()) +
                                  ") times coordinates up to " + std::to_string(largest) + " overflow " +
                                  (limit == FLT_MAX ? "float: use --precision double or smaller weights"
                                                    : "double: use smaller weights"));
  }
  return write_frames(
      backend, shapes[0], n_total, args.out, common,
      [&](const FrameSink& sink) { blend(backend, problem, sink); },
      [&](int first, int count) { return blend_reference(problem, first, count); });
}

struct AffineArgs {
  std::vector<std::string> inputs;
  int n_frames = 0;
  std::string fit = "svd", decomposition = "polar", reflections = "refuse";
  int turns = 0;
  OutputArgs out;
};

int run_affine(const AffineArgs& args, const Common& common) {
  const auto shapes = read_corresponding(args.inputs);
  AffineOptions options;
  options.fit = args.fit == "normal" ? FitMethod::normal_equations : FitMethod::svd;
  options.decomposition = args.decomposition == "svd"      ? Decomposition::svd
                          : args.decomposition == "linear" ? Decomposition::linear
                                                           : Decomposition::polar;
  options.reflections = args.reflections == "flip" ? ReflectionPolicy::flip_smallest : ReflectionPolicy::refuse;
  options.turns = args.turns;
  const auto selection = select_frames(args.out, shapes[0], args.n_frames, common, args.inputs);
  if (selection.empty()) return nothing_to_write(common);
  const AffinePlan plan = make_affine_plan(shapes[0].V, shapes[1].V, options);
  const auto ts = pick(uniform_ts(args.n_frames), selection);
  const Backend backend = open_backend(common);
  check_precision_range(shapes, backend);
  if (!common.quiet) {
    std::fprintf(stderr, "morphcl: affine map of rank %d, rotation %.6g degrees%s\n", plan.rank,
                 rotation_angle(plan.decomposition == Decomposition::svd ? plan.Ra : plan.R, plan.turns) * 180 / 3.14159265358979323846,
                 plan.flipped ? " (a reflection, flipped along the smallest singular direction)" : "");
  }
  return write_frames(
      backend, shapes[0], args.n_frames, args.out, common,
      [&](const FrameSink& sink) { affine(backend, plan, shapes[0].V, ts, sink); },
      [&](int first, int count) {
        return affine_frames_reference(plan, shapes[0].V, std::vector<double>(ts.begin() + first, ts.begin() + first + count));
      });
}

struct IntrinsicArgs {
  std::vector<std::string> inputs;
  int n_frames = 0;
  std::string anchor = "centroid";
  OutputArgs out;
};

// --anchor centroid | vertex:K with 0 <= K < n_vertices.
void parse_anchor(const std::string& spec, int n_vertices, Anchor& anchor, int& anchor_vertex) {
  if (spec == "centroid") {
    anchor = Anchor::centroid;
    return;
  }
  const std::string prefix = "vertex:";
  const std::string index = spec.rfind(prefix, 0) == 0 ? spec.substr(prefix.size()) : "";
  char* end = nullptr;
  const long k = std::strtol(index.c_str(), &end, 10);
  if (index.empty() || *end != '\0' || k < 0 || k >= n_vertices)
    throw Error(Exit::usage,
                "--anchor " + spec + ": expected centroid or vertex:K with 0 <= K < " + std::to_string(n_vertices));
  anchor = Anchor::vertex;
  anchor_vertex = static_cast<int>(k);
}

int run_intrinsic(const IntrinsicArgs& args, const Common& common) {
  const auto shapes = read_corresponding(args.inputs);
  if (!shapes[0].is_polygon())
    throw Error(Exit::usage, shapes[0].source + ": intrinsic interpolation is for 2-D polygons (.txt or .xy files)");
  IntrinsicOptions options;
  parse_anchor(args.anchor, shapes[0].n_vertices(), options.anchor, options.anchor_vertex);
  const auto selection = select_frames(args.out, shapes[0], args.n_frames, common, args.inputs);
  if (selection.empty()) return nothing_to_write(common);
  const IntrinsicPlan plan = make_intrinsic_plan(shapes[0].V, shapes[1].V, options);
  const auto ts = pick(uniform_ts(args.n_frames), selection);
  const Backend backend = open_backend(common);
  check_precision_range(shapes, backend);
  return write_frames(
      backend, shapes[0], args.n_frames, args.out, common,
      [&](const FrameSink& sink) { intrinsic(backend, plan, ts, sink); },
      [&](int first, int count) {
        return intrinsic_frames_reference(plan, std::vector<double>(ts.begin() + first, ts.begin() + first + count));
      });
}

struct DifferentialArgs {
  std::vector<std::string> inputs;
  int n_frames = 0;
  std::string mask, onset, anchors, solve = "dirichlet", laplacian = "uniform", warm_start = "bisection",
              preconditioner = "amg";
  double duration = 0.25;
  bool per_frame = false, allow_unconverged = false;
  double tolerance = 0;
  int max_iterations = 0;
  OutputArgs out;
};

int run_differential(const DifferentialArgs& args, const Common& common) {
  const auto shapes = read_corresponding(args.inputs);
  if (args.mask.empty() == args.onset.empty())
    throw Error(Exit::usage, "give one transition state: --mask FILE, or --onset FILE with --duration D");

  const int n = shapes[0].n_vertices();
  const auto selection =
      select_frames(args.out, shapes[0], args.n_frames, common, {args.inputs[0], args.inputs[1], args.mask, args.onset,
                                                                  args.anchors});
  if (selection.empty()) return nothing_to_write(common);
  const Eigen::VectorXd mask = !args.mask.empty() ? read_mask(args.mask, n) : Eigen::VectorXd();
  const Eigen::MatrixXd full_state = !args.mask.empty()
                                        ? mask_state(mask, args.n_frames)
                                        : onset_state(read_mask(args.onset, n), args.duration, args.n_frames);
  DifferentialOptions options;
  options.solve = args.solve == "least-squares" ? Solve::least_squares : Solve::dirichlet;
  options.laplacian = args.laplacian == "cotangent" ? LaplacianKind::cotangent : LaplacianKind::uniform;
  if (!args.anchors.empty()) options.anchors = read_indices(args.anchors, n);
  // The plan (its anchors) comes from the whole run, so a frame does not depend on which others are selected.
  const DifferentialPlan plan = make_differential_plan(shapes[0], shapes[1], full_state, options);
  const Eigen::MatrixXd state = pick_rows(full_state, selection);
  const Backend backend = open_backend(common);
  check_precision_range(shapes, backend);
  if (!common.quiet)
    std::fprintf(stderr, "morphcl: %d free vertices, %d anchors\n", plan.n_free(), plan.n_anchors());
  // On a device, every frame's system is one block for the batched PCG; the reference factors once (LDLT).
  const double tolerance = args.tolerance > 0 ? args.tolerance : backend.precision == Precision::f64 ? 1e-10 : 1e-5;
  DifferentialSolveOptions solve;
  solve.tolerance = tolerance;
  solve.max_iterations = args.max_iterations;
  solve.allow_unconverged = args.allow_unconverged;
  solve.preconditioner = args.preconditioner == "jacobi" ? Preconditioner::jacobi : Preconditioner::amg;
  solve.warm_start = args.warm_start == "zero"         ? WarmStart::zero
                     : args.warm_start == "linear"     ? WarmStart::linear
                     : args.warm_start == "bisection"  ? WarmStart::bisection
                     : args.warm_start == "projection" ? WarmStart::projection
                                                       : WarmStart::neighbours;
  // A mask is separable: one solve, then every frame is a blend of the source and that solution. The mask itself
  // is the basis state, whichever frames are selected: frame k = A + t_k (X_mask - A).
  std::optional<SeparableState> separable;
  if (!args.mask.empty() && !args.per_frame) {
    separable.emplace();
    separable->masks = mask;
    separable->curves = pick_rows(two_shape_weights(args.n_frames).rightCols(1), selection);
  }
  // --check: K factored once before the run, each block's reference frames made as the block is compared.
  std::optional<DifferentialReference> reference;
  if (args.out.check) reference.emplace(plan);
  return write_frames(
      backend, shapes[0], args.n_frames, args.out, common,
      [&](const FrameSink& sink) {
        DifferentialRun run;
        differential(backend, plan, state, solve, sink, &run, separable, true);
        const DifferentialSolveStats& stats = run.stats;
        if (common.quiet) return;
        if (run.separable_terms > 0) {
          std::fprintf(stderr,
                       "morphcl: separable mask: %d solve%s (%d iterations, worst relative residual %.2e), then the "
                       "frames by the blend kernel\n",
                       run.separable_terms, run.separable_terms == 1 ? "" : "s", stats.iterations,
                       stats.worst_residual);
          return;
        }
        if (backend.is_reference()) return;
        if (!stats.unconverged.empty()) {
          std::string frames;
          for (std::size_t k = 0; k < stats.unconverged.size() && k < 20; ++k)
            frames += (k ? ", " : "") + std::to_string(selection[static_cast<std::size_t>(stats.unconverged[k])] + 1);
          if (stats.unconverged.size() > 20) frames += ", ...";
          std::fprintf(stderr,
                       "morphcl: warning: %zu frame%s kept short of the tolerance %.0e (--allow-unconverged): %s\n",
                       stats.unconverged.size(), stats.unconverged.size() == 1 ? "" : "s", tolerance, frames.c_str());
        }
        std::fprintf(stderr,
                     "morphcl: batched PCG on %s, %s: %d right-hand sides, warm start %s, %d iterations%s, %ld "
                     "block products, worst relative residual %.2e (tolerance %.0e)\n",
                     backend.describe().c_str(), stats.solver.c_str(), stats.columns, args.warm_start.c_str(),
                     stats.iterations,
                     stats.second_pass_iterations > 0 ? (" then " + std::to_string(stats.second_pass_iterations)).c_str()
                                                      : "",
                     stats.products, stats.worst_residual, tolerance);
      },
      [&](int first, int count) { return reference->frames(state, first, count); },
      // An iterative solve to a relative residual: positions carry about cond(K) times that; a separable run is
      // one solve in double where the device has fp64, then the blend.
      backend.precision == Precision::f64 ? 1e-6 : 1e-3);
}

struct ArapArgs {
  std::vector<std::string> inputs;
  int n_frames = 0, seed_face = -1, turns = 0;
  std::string anchor = "centroid", warm_start = "projection", preconditioner = "amg";
  OutputArgs out;
};

int run_arap(const ArapArgs& args, const Common& common) {
  const auto shapes = read_corresponding(args.inputs);
  ArapOptions options;
  options.seed_face = args.seed_face;
  options.turns = args.turns;
  parse_anchor(args.anchor, shapes[0].n_vertices(), options.anchor, options.anchor_vertex);
  const auto selection = select_frames(args.out, shapes[0], args.n_frames, common, args.inputs);
  if (selection.empty()) return nothing_to_write(common);
  const ArapPlan plan = make_arap_plan(shapes[0], shapes[1], options);
  const auto ts = pick(uniform_ts(args.n_frames), selection);
  const Backend backend = open_backend(common);
  check_precision_range(shapes, backend);
  if (!common.quiet)
    std::fprintf(stderr,
                 "morphcl: as-rigid-as-possible: %d triangles in %d-D, %d part%s, %d free vertices; rotations from "
                 "%.6g to %.6g degrees (seed face %d)\n",
                 plan.n_faces(), plan.dim, plan.n_components(), plan.n_components() == 1 ? "" : "s", plan.n_free(),
                 plan.angle.minCoeff() * 180 / 3.14159265358979323846,
                 plan.angle.maxCoeff() * 180 / 3.14159265358979323846, plan.seeds.front());
  return write_frames(
      backend, shapes[0], args.n_frames, args.out, common,
      [&](const FrameSink& sink) {
        ArapSolveStats stats;
        arap(backend, plan, ts, sink, &stats, 0,
             args.warm_start == "linear"       ? ArapWarmStart::linear
             : args.warm_start == "neighbours" ? ArapWarmStart::neighbours
                                               : ArapWarmStart::projection,
             args.preconditioner == "jacobi" ? Preconditioner::jacobi : Preconditioner::amg);
        if (!common.quiet && !backend.is_reference())
          std::fprintf(stderr,
                       "morphcl: batched PCG on %s, %s: %d right-hand sides, warm start %s, %d iterations (%d "
                       "after the first pass), %ld block products, worst relative residual %.2e; right-hand sides "
                       "%.3f s, solve %.3f s, placing %.3f s%s\n",
                       backend.describe().c_str(), stats.solver.c_str(), stats.columns, args.warm_start.c_str(),
                       stats.iterations,
                       stats.second_pass_iterations, stats.products,
                       stats.worst_residual, stats.rhs_seconds, stats.solve_seconds, stats.place_seconds,
                       stats.promoted > 0 ? "; float stopped gaining, the last corrections in double" : "");
      },
      [&](int first, int count) {
        return arap_frames_reference(plan, std::vector<double>(ts.begin() + first, ts.begin() + first + count));
      },
      // An iterative solve to a relative residual: positions carry about cond(K) times that.
      backend.precision == Precision::f64 ? 1e-6 : 1e-3);
}

int run_demo_command(const std::string& dir, const Common& common) {
  const Backend backend = open_backend(common);
  run_demo(backend, dir, std::cout, write_cli_preview);
  const auto figure = write_triangle_figure(dir + "/figure-4-4");
  const auto arm = write_arm_figure(dir + "/figure-arm");
  std::cout << "  figures          the chapter's Figure 4.4 (one triangle, four interpolations); the arm, intrinsic "
               "vs linear\n                   -> "
            << figure[0] << ", " << figure[1] << ", " << arm[0] << ", " << arm[1] << "\n";
  return 0;
}

int run_figure(const std::string& name, const std::string& stem) {
  if (name != "triangle" && name != "arm") throw Error(Exit::usage, "unknown figure '" + name + "' (known: triangle, arm)");
  for (const auto& path : name == "triangle" ? write_triangle_figure(stem) : write_arm_figure(stem))
    std::printf("%s\n", path.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"morphcl: in-between frames of corresponding shapes, on OpenCL devices, checked against an Eigen reference"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "morphcl 0.1.0");

  Common common;
  auto* devices = app.add_subcommand("devices", "list OpenCL platforms and devices");

  std::string demo_dir = "morphcl-demo";
  auto* demo = app.add_subcommand("demo", "every method on built-in shapes; writes frames to ./morphcl-demo");
  demo->add_option("-o,--output", demo_dir, "folder for the demo's frames");
  add_common(*demo, common);

  LinearArgs linear_args;
  auto* linear = app.add_subcommand("linear", "n-way linear blend (eq. 4.1) with per-vertex transition states");
  linear->add_option("shapes", linear_args.inputs, "corresponding shapes: .obj .off .ply (meshes), .txt .xy (polygons)")
      ->required()
      ->expected(2, 1 << 20);
  linear->add_option("-n,--count", linear_args.n_frames, "number of frames for two shapes: t = i/(N-1)")
      ->check(kDecimal)
      ->check(CLI::Range(1, 100000000));
  linear->add_option("--weights", linear_args.weights, "weights file: one row per frame, one column per shape");
  linear->add_option("--mask", linear_args.mask, "per-vertex transition factors in [0, 1], one per line");
  add_output(*linear, linear_args.out);
  add_common(*linear, common);

  AffineArgs affine_args;
  auto* affine_cmd = app.add_subcommand("affine", "orientation-aware interpolation: A(t) = R^t ((1-t) I + t S) (eq. 4.5)");
  affine_cmd->add_option("shapes", affine_args.inputs, "source and target: .obj .off .ply (meshes), .txt .xy (polygons)")
      ->required()
      ->expected(2);
  affine_cmd->add_option("-n,--count", affine_args.n_frames, "number of frames: t = i/(N-1)")
      ->required()
      ->check(kDecimal)
      ->check(CLI::Range(1, 100000000));
  affine_cmd->add_option("--decomposition", affine_args.decomposition,
                         "polar (eq. 4.5, default), svd (R_a^t ((1-t) I + t D) R_b^t) or linear ((1-t) I + t A)")
      ->check(CLI::IsMember({"polar", "svd", "linear"}));
  affine_cmd->add_option("--fit", affine_args.fit, "svd (default: handles flat and collinear shapes) or normal")
      ->check(CLI::IsMember({"svd", "normal"}));
  affine_cmd->add_option("--turns", affine_args.turns, "extra full turns of the rotation (0: the short way round)")
      ->check(kDecimal)
      ->check(CLI::Range(-1000, 1000));
  affine_cmd->add_option("--reflections", affine_args.reflections,
                         "refuse (default) mirror-image shapes, or flip the smallest singular direction")
      ->check(CLI::IsMember({"refuse", "flip"}));
  add_output(*affine_cmd, affine_args.out);
  add_common(*affine_cmd, common);

  IntrinsicArgs intrinsic_args;
  auto* intrinsic_cmd =
      app.add_subcommand("intrinsic", "2-D polygons: edge lengths and headings interpolated, closed (Sederberg)");
  intrinsic_cmd->add_option("shapes", intrinsic_args.inputs, "source and target polygons: .txt or .xy")
      ->required()
      ->expected(2);
  intrinsic_cmd->add_option("-n,--count", intrinsic_args.n_frames, "number of frames: t = i/(N-1)")
      ->required()
      ->check(kDecimal)
      ->check(CLI::Range(1, 100000000));
  intrinsic_cmd->add_option("--anchor", intrinsic_args.anchor,
                            "centroid (default: the vertex centroid moves linearly) or vertex:K");
  add_output(*intrinsic_cmd, intrinsic_args.out);
  add_common(*intrinsic_cmd, common);

  DifferentialArgs differential_args;
  auto* differential_cmd = app.add_subcommand(
      "differential", "local morphing in differential (Laplacian) coordinates, reconstructed by a Poisson solve");
  differential_cmd->add_option("shapes", differential_args.inputs, "source and target meshes (or polygons)")
      ->required()
      ->expected(2);
  differential_cmd->add_option("-n,--count", differential_args.n_frames, "number of frames: t = i/(N-1)")
      ->required()
      ->check(kDecimal)
      ->check(CLI::Range(1, 100000000));
  differential_cmd->add_option("--mask", differential_args.mask, "per-vertex factors in [0, 1]: t_i = m_i t");
  differential_cmd->add_option("--onset", differential_args.onset,
                               "per-vertex start times in [0, 1]: t_i = smoothstep((t - s_i) / D)");
  differential_cmd->add_option("--duration", differential_args.duration, "D for --onset (default 0.25)")
      ->check(kPositive);
  differential_cmd->add_option("--anchors", differential_args.anchors,
                               "0-based vertex indices, one per line (default: the vertices that never move)");
  differential_cmd->add_option("--solve", differential_args.solve, "dirichlet (default) or least-squares")
      ->check(CLI::IsMember({"dirichlet", "least-squares"}));
  differential_cmd->add_flag("--per-frame", differential_args.per_frame,
                             "solve every frame even when the state is separable (a --mask: by default one solve, "
                             "then the frames by the blend kernel)");
  differential_cmd->add_option("--warm-start", differential_args.warm_start,
                               "where the device PCG starts: bisection (default: every 2^k-th frame first, then the "
                               "frames between from their solved neighbours), projection (the first and last frame, "
                               "then halfway between solved ones, each from the projection onto the frames solved "
                               "before it), neighbours (every other frame first), linear (the linear blend) or zero")
      ->check(CLI::IsMember({"projection", "neighbours", "bisection", "linear", "zero"}));
  differential_cmd->add_option("--preconditioner", differential_args.preconditioner,
                               "of the device PCG: amg (default: smoothed-aggregation multigrid) or jacobi")
      ->check(CLI::IsMember({"amg", "jacobi"}));
  differential_cmd->add_option("--tolerance", differential_args.tolerance,
                               "relative residual every frame's solve must reach (default 1e-5 in float, 1e-10 in "
                               "double)")
      ->check(kPositive);
  differential_cmd->add_option("--max-iterations", differential_args.max_iterations,
                               "PCG iterations per pass at most (default: max(1000, 4 x free vertices))")
      ->check(kDecimal)
      ->check(CLI::Range(1, 1000000000));
  differential_cmd->add_flag("--allow-unconverged", differential_args.allow_unconverged,
                             "keep frames whose solve stagnates short of the tolerance, naming them on stderr "
                             "(default: exit 70)");
  differential_cmd->add_option("--laplacian", differential_args.laplacian, "uniform (default) or cotangent")
      ->check(CLI::IsMember({"uniform", "cotangent"}));
  add_output(*differential_cmd, differential_args.out);
  add_common(*differential_cmd, common);

  ArapArgs arap_args;
  auto* arap_cmd = app.add_subcommand(
      "arap", "as-rigid-as-possible: per-triangle rotations and stretches interpolated, the frame by one solve");
  arap_cmd->add_option("shapes", arap_args.inputs, "source and target triangulations: .obj .off .ply (z = 0: 2-D)")
      ->required()
      ->expected(2);
  arap_cmd->add_option("-n,--count", arap_args.n_frames, "number of frames: t = i/(N-1)")
      ->required()
      ->check(kDecimal)
      ->check(CLI::Range(1, 100000000));
  arap_cmd->add_option("--seed-face", arap_args.seed_face,
                       "the triangle whose rotation angle seeds the propagation (default: the largest)")
      ->check(kNonNegative);
  arap_cmd->add_option("--turns", arap_args.turns, "extra full turns of the seed's rotation (0: the short way round)")
      ->check(kDecimal)
      ->check(CLI::Range(-1000, 1000));
  arap_cmd->add_option("--anchor", arap_args.anchor, "centroid (default: the vertex centroid moves linearly) or vertex:K");
  arap_cmd->add_option("--warm-start", arap_args.warm_start,
                       "where the device PCG starts: projection (default: the first and last frame, then halfway "
                       "between solved ones, each from the projection onto the frames solved before it), "
                       "neighbours (every other frame first, the rest from their neighbours) or linear (the "
                       "linear blend)")
      ->check(CLI::IsMember({"projection", "neighbours", "linear"}));
  arap_cmd->add_option("--preconditioner", arap_args.preconditioner,
                       "of the device PCG: amg (default: smoothed-aggregation multigrid) or jacobi")
      ->check(CLI::IsMember({"amg", "jacobi"}));
  add_output(*arap_cmd, arap_args.out);
  add_common(*arap_cmd, common);

  std::vector<std::string> info_inputs;
  int info_frames = 100;
  bool info_json = false;
  auto* info = app.add_subcommand("info", "shapes: counts, extent, topology, defects, correspondence, memory of a run");
  info->add_option("shapes", info_inputs, "shapes: .obj .off .ply (meshes), .txt .xy (polygons)")->required()->expected(1, 1 << 20);
  info->add_option("-n,--count", info_frames, "frames of the run to size (default 100)")->check(kDecimal)
      ->check(CLI::Range(1, 100000000));
  info->add_flag("--json", info_json, "one JSON document instead of text");

  std::string figure_name, figure_stem = "figure-4-4";
  auto* figure = app.add_subcommand("figure", "draw a figure of the chapter as SVG and PNG");
  figure->add_option("name", figure_name,
                     "triangle: Figure 4.4, one triangle by four interpolations; arm: intrinsic vs linear, a bent arm")
      ->required();
  figure->add_option("-o,--output", figure_stem, "output name without extension (writes NAME.svg and NAME.png)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return static_cast<int>(Exit::usage);
  }

  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "-q" || a == "--quiet" || a == "--resume" || a == "--no-overwrite" || a.rfind("--progress=", 0) == 0)
      continue;
    if (a == "--progress") {
      ++k;
      continue;
    }
    common.run_key += a + '\0';
  }
  const char* device_env = std::getenv("MORPHCL_DEVICE");
  common.run_key += std::string("MORPHCL_DEVICE=") + (device_env ? device_env : "");
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  try {
    if (*devices) return run_devices();
    if (*info) return run_info(info_inputs, info_frames, info_json, stdout);
    if (*demo) return run_demo_command(demo_dir, common);
    if (*linear) return run_linear(linear_args, common);
    if (*affine_cmd) return run_affine(affine_args, common);
    if (*intrinsic_cmd) return run_intrinsic(intrinsic_args, common);
    if (*differential_cmd) return run_differential(differential_args, common);
    if (*arap_cmd) return run_arap(arap_args, common);
    if (*figure) return run_figure(figure_name, figure_stem);
  } catch (const Interrupted& stop) {
    return 128 + stop.signal;  // what a shell reports for a process ended by the signal: 130, 143
  } catch (const Error& e) {
    std::fprintf(stderr, "morphcl: error: %s\n", e.what());
    return e.exit_code();
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "morphcl: error: out of memory\n");
    return static_cast<int>(Exit::software);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "morphcl: internal error: %s\n", e.what());
    return static_cast<int>(Exit::software);
  }
  return static_cast<int>(Exit::usage);
}
