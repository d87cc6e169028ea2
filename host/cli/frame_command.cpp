// The frame-producing commands' shared half: options, the choice of frames, and the writing of frames.
#include "cli/frame_command.hpp"

#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cfloat>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <set>
#include <type_traits>
#include <utility>

#include "cli/preview_cli.hpp"
#include "cli/progress.hpp"
#include "cli/ranks.hpp"
#include "morphcl/check.hpp"
#include "morphcl/io/preview.hpp"
#include "morphcl/io/shard.hpp"
#include "morphcl/runtime/device.hpp"
#include "morphcl/methods/normals.hpp"
#include "morphcl/parallel_rows.hpp"

namespace morphcl::cli {
namespace {

// The handler puts the default action back, so that a second signal ends the run at once.
volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_stop_signal(int signal) {
  g_signal = signal;
  std::signal(signal, SIG_DFL);
}

const char* signal_name(int signal) { return signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : "a signal"; }

/// 64-bit FNV-1a of `text` (continuing from `hash`).
std::uint64_t fnv1a(const std::string& text, std::uint64_t hash = 14695981039346656037ull) {
  for (const unsigned char c : text) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  return hash;
}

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

/// The key of this run: its options, its device, and every input's bytes, as 16 hex digits.
std::string run_key(const Common& common, const std::vector<std::string>& inputs) {
  std::uint64_t key = fnv1a(common.run_key);
  // Each input's bytes in chunks of 1 MiB, eight at a time (FNV-1a's multiply per byte took 0.3 s over two
  // 78 MB meshes), the last few one by one.
  std::vector<unsigned char> chunk(std::size_t(1) << 20);
  for (const auto& path : inputs) {
    if (path.empty()) continue;
    key = fnv1a(path + "\n", key);
    std::FILE* in = std::fopen(path.c_str(), "rb");
    if (!in) continue;  // the readers name a missing input; the key only has to differ
    std::size_t got = 0;
    while ((got = std::fread(chunk.data(), 1, chunk.size(), in)) > 0) {
      std::size_t k = 0;
      for (; k + 8 <= got; k += 8) {
        std::uint64_t word = 0;
        for (std::size_t b = 0; b < 8; ++b) word |= static_cast<std::uint64_t>(chunk[k + b]) << (8 * b);
        key = (key ^ word) * 1099511628211ull;
      }
      for (; k < got; ++k) key = (key ^ chunk[k]) * 1099511628211ull;
    }
    std::fclose(in);
  }
  char text[32];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(key));
  return text;
}

// Usage errors found before any work: an output that is an input, "-o -", an empty --frames.
void check_outputs(const OutputArgs& out, const OutputSpec& spec, const std::vector<int>& selection,
                   const std::vector<std::string>& inputs) {
  const auto ids = file_ids(inputs);
  const auto refuse_if_input = [&](const std::string& path) {
    struct stat info {};
    if (stat(path.c_str(), &info) == 0 && ids.count({info.st_dev, info.st_ino}))
      throw Error(Exit::usage, "the output " + path +
                                   " is one of the inputs: it would be overwritten; write the "
                                   "frames elsewhere (-o)");
  };
  if (is_single_file(spec.format)) {
    refuse_if_input(spec.pattern);
  } else {
    for (const int frame : selection) refuse_if_input(frame_path(spec, frame));
  }
  if (!out.preview.empty()) refuse_if_input(out.preview);
}

/// This process's peak resident memory so far, in MiB (Linux reports ru_maxrss in KiB).
double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

// "frame K (vertex i, coordinate c) is X" for the first value of `block` that is not finite (K counted from 1,
// in the whole run, through the frame selection), or "" if all are.
std::string describe_non_finite(const FrameBlock& block, const std::vector<int>* selection) {
  const auto bad = first_non_finite(block);
  if (!bad) return "";
  const int frame = selection ? (*selection)[static_cast<std::size_t>(bad->frame)] : bad->frame;
  char text[160];
  std::snprintf(text, sizeof text, "frame %d (vertex %d, coordinate %d) is %g", frame + 1, bad->vertex,
                bad->coordinate, bad->value);
  return text;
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

}  // namespace

const CLI::Validator kDecimal(
    [](std::string& text) -> std::string {
      const std::size_t start = !text.empty() && (text[0] == '-' || text[0] == '+') ? 1 : 0;
      if (text.size() == start || text.find_first_not_of("0123456789", start) != std::string::npos)
        return "'" + text + "' is not a whole number in decimal digits";
      return "";
    },
    "INT", "decimal");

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

static RankRun g_rank_run;  // what this rank of an MPI run writes (one rank per process)

bool stop_requested() { return g_signal != 0; }
int stop_signal() { return g_signal ? static_cast<int>(g_signal) : SIGINT; }

void install_stop_handlers() {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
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
  std::string spec = device_spec(common.device);
  // The ranks of a node take its GPUs in turn.
  if (ranks().local_size > 1 && (spec.empty() || spec == "gpu")) {
    std::vector<std::string> gpus;
    for (const auto& d : list_devices())
      if (d.type == "gpu") gpus.push_back(d.index());
    if (!gpus.empty()) spec = gpus[static_cast<std::size_t>(ranks().local_rank) % gpus.size()];
  }
  return Backend::open(spec, precision);
}

PendingBackend::PendingBackend(const Common& common, std::vector<std::string> programs)
    : future_(std::async(std::launch::async, [common, programs = std::move(programs)] {
        Backend backend = open_backend(common);
        if (!backend.is_reference()) build_programs(backend.device, backend.precision, programs);
        return backend;
      })) {}

Backend PendingBackend::get() { return future_.get(); }

void set_run_key(Common& common, int argc, char** argv) {
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "-q" || a == "--quiet" || a == "--resume" || a == "--no-overwrite" || a.rfind("--progress=", 0) == 0)
      continue;
    // The shard is not part of the run: every shard of one command has the run's key.
    if (a.rfind("--shard=", 0) == 0) continue;
    if (a == "--progress" || a == "--shard") {
      ++k;
      continue;
    }
    common.run_key += a + '\0';
  }
  const char* device_env = std::getenv("MORPHCL_DEVICE");
  common.run_key += std::string("MORPHCL_DEVICE=") + (device_env ? device_env : "");
}

void add_output(CLI::App& app, OutputArgs& out) {
  app.add_option("-o,--output", out.output,
                 "a folder, a pattern (name.%04d.obj), name.obj (-> name.0001.obj ...) or name.npy");
  app.add_option("--format", out.format,
                 "obj, ply, off, txt, svg, vtu, msh (sequences), npy, pc2, mdd, glb, usda (one file) (default: from -o, else the "
                 "input's)");
  out.frames_option =
      app.add_option("--frames", out.frames,
                     "frames to write, 1-based: comma-separated N, A-B or A-B:S (every S-th), e.g. 1-100,120-200:2 "
                     "(default: all)");
  app.add_option("--shard", out.shard,
                 "I/N: only the I-th of N contiguous parts of the frames (render-farm tasks, job arrays); a sequence "
                 "gets them under their numbers, a single file goes to FILE.shard-I-of-N for `morphcl merge FILE`");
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

FrameRun select_frames(const OutputArgs& out, const Shape& topology, int n_total, const Common& common,
                       const std::vector<std::string>& inputs) {
  if (out.output == "-")
    throw Error(Exit::usage, "-o -: frames cannot go to standard output; give a folder, a pattern or a file name");
  if (out.frames_option && out.frames_option->count() > 0 && out.frames.find_first_not_of(" \t") == std::string::npos)
    throw Error(Exit::usage, "--frames '" + out.frames +
                                 "': no frames selected; give items like 7, 1-100 or "
                                 "1-100:2 (leave --frames out for every frame)");
  std::vector<int> selection = parse_frame_selection(out.frames, n_total);
  FrameRun run;
  run.n_total = n_total;
  run.spec = make_output_spec(out.output, out.format, "frame", topology, n_total, false);
  OutputSpec& spec = run.spec;
  const bool f64 = common.precision == "double" || is_reference(device_spec(common.device));
  const bool mpi = !common.rank_shard.empty();
  if (mpi && !out.shard.empty())
    throw Error(Exit::usage, "--shard " + out.shard + " under mpirun: the ranks are the shards; leave --shard out");
  const std::string shard = mpi ? common.rank_shard : out.shard;
  if (mpi) {
    g_rank_run.single_file = is_single_file(spec.format) ? spec.pattern : "";
    g_rank_run.n_frames = static_cast<int>(selection.size());
  }
  if (!shard.empty()) {
    int index = 0, count = 0;
    parse_shard(shard, index, count);
    if (!out.preview.empty())
      throw Error(Exit::usage, std::string(mpi ? "--preview under mpirun" : "--shard with --preview") +
                                   ": each shard would draw only its own frames into " + out.preview +
                                   "; make the preview in a run of its own");
    if (is_single_file(spec.format)) {
      spec.frames = selection;
      spec = shard_spec(spec, n_total, index, count, run_key(common, inputs));
      selection = spec.frames;
    } else {
      const ShardRange range = shard_range(static_cast<int>(selection.size()), index, count);
      selection = std::vector<int>(selection.begin() + range.first, selection.begin() + range.first + range.n_frames);
      spec.shard.index = index;  // the writer claims only this shard's part of the folder
      spec.shard.count = count;
    }
  }
  check_outputs(out, spec, selection, inputs);
  const bool shard_file = spec.shard.count > 0 && is_single_file(spec.format);
  if (shard_file) {
    // A shard file is written whole or not at all: with --no-overwrite or --resume, one of this run that is there
    // already is kept; another run's is replaced.
    struct stat info {};
    if ((out.no_overwrite || out.resume) && stat(spec.pattern.c_str(), &info) == 0) {
      std::string why;
      try {
        if (read_shard_info(spec.pattern).key == spec.shard.key) selection.clear();
        else why = "it is a shard of another run";
      } catch (const Error& e) {
        why = e.what();
      }
      if (!common.quiet && !why.empty())
        std::fprintf(stderr, "morphcl: note: %s is replaced: %s\n", spec.pattern.c_str(), why.c_str());
    }
  } else if (is_single_file(spec.format) && is_resumable(spec.format)) {
    spec.resume_key = run_key(common, inputs);
    const ResumeState found =
        find_resumable(spec, topology, static_cast<int>(selection.size()), f64 ? Precision::f64 : Precision::f32);
    if (out.resume) {
      if (!out.preview.empty())
        throw Error(Exit::usage, "--resume with --preview: the preview needs every frame; make it in a run of its own");
      if (found.found && !found.problem.empty())
        throw Error(Exit::data, "--resume: " + spec.pattern + ".partial cannot be continued: " + found.problem +
                                    "; run without --resume to start over");
      spec.resume_frames = found.frames;
      if (!common.quiet)
        std::fprintf(stderr,
                     found.found ? "morphcl: --resume: %d of %zu frames are in %s.partial; continuing\n"
                                 : "morphcl: --resume: %d of %zu frames: no %s.partial to continue; "
                                   "starting from the first frame\n",
                     found.frames, selection.size(), spec.pattern.c_str());
      run.compute.assign(selection.begin() + found.frames, selection.end());
      run.selected = std::move(selection);
      return run;
    }
    if (found.found && !common.quiet)
      std::fprintf(stderr,
                   "morphcl: note: %s.partial, left by an interrupted run, is replaced (--resume continues "
                   "it instead)\n",
                   spec.pattern.c_str());
  } else if (out.resume && is_single_file(spec.format)) {
    throw Error(Exit::usage, std::string("--resume: ") + extension_of(spec.format) +
                                 " files are assembled whole at the end and cannot be continued; pc2, npy and mdd "
                                 "can");
  }
  if ((out.no_overwrite || out.resume) && !shard_file) {
    const std::size_t before = selection.size();
    selection = frames_not_written(spec, selection);
    if (!common.quiet && selection.size() < before)
      std::fprintf(stderr, "morphcl: --no-overwrite: %zu of %zu frames are already written\n",
                   before - selection.size(), before);
  }
  run.compute = selection;
  run.selected = std::move(selection);
  return run;
}

const RankRun& rank_run() { return g_rank_run; }

int nothing_to_write(const Common& common) {
  if (!common.quiet) std::fprintf(stderr, "morphcl: every selected frame is already written; nothing to do\n");
  return 0;
}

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

int write_frames(const Backend& backend, const Shape& topology, const FrameRun& run, const OutputArgs& args,
                 const Common& common, const std::function<void(const FrameSink&)>& produce, const Reference& reference,
                 double check_tolerance) {
  // The writer gets the selected frames, named by their place in the whole run.
  if (args.normals && topology.is_skeleton())
    throw Error(Exit::usage, topology.source + " is a skeleton: vertex normals need faces, and it has none");
  if (args.normals && topology.is_tet_mesh())
    throw Error(Exit::usage, topology.source + " is a tetrahedral mesh: vertex normals need a surface's faces");
  OutputSpec spec = run.spec;
  create_output_folder(spec);
  spec.frames = run.selected;
  spec.normals = args.normals;
  spec.fps = args.fps;
  spec.stop = [] { return g_signal != 0; };
  spec.resume_precision = backend.is_reference() ? Precision::f64 : backend.precision;
  const int resumed = spec.resume_frames;  // the method's frame k is the writer's frame resumed + k
  const int n_frames = static_cast<int>(run.selected.size());
  // Written on a thread while the next blocks are computed; the queue holds at most 2 x 16 MiB of frames.
  AsyncFrameWriter writer(spec, topology, n_frames);
  std::optional<FrameNormals> normals;
  if (args.normals) normals.emplace(backend, topology.F, topology.n_vertices());
  Discrepancy discrepancy;
  // Only the preview's frames are copied, and only when a preview is asked for.
  std::optional<PreviewCapture> preview;
  if (!args.preview.empty()) preview.emplace(preview_frame_indices(n_frames, args.preview_frames));
  Progress progress(
      common.quiet ? ProgressMode::none : parse_progress_mode(args.progress, isatty(STDERR_FILENO) == 1), n_frames,
      [](const std::string& text) { std::fputs(text.c_str(), stderr); }, {}, args.progress != "auto");
  const auto start = std::chrono::steady_clock::now();
  const std::vector<int>* selection = &run.selected;
  std::vector<std::string> paths;
  try {
    produce([&](const FrameBlock& computed) {
      FrameBlock block = computed;
      block.first_frame += resumed;
      const std::string bad = describe_non_finite(block, selection);
      if (!bad.empty())
        throw Error(Exit::software, bad +
                                        ": the method's arithmetic overflowed or failed on these inputs; that "
                                        "frame and the ones after it were not written");
      writer.write(normals ? normals->add_normals(block) : block);
      if (preview) (*preview)(block);
      if (args.check) discrepancy.merge(compare(computed, reference(computed.first_frame, computed.n_frames).data()));
      progress.update(block.first_frame + block.n_frames);
      if (g_signal) throw Interrupted{g_signal};
      if (peer_failed()) throw PeerFailed{};  // the writer's temporaries go with it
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
    for (int& f : numbers) f = run.selected[static_cast<std::size_t>(f)];
    write_cli_preview(args.preview, topology, numbers, preview->frames());
    paths.push_back(args.preview);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // A rank's shard file is not an output: rank 0 names the merged file.
  if (common.rank_shard.empty() || !is_single_file(spec.format))
    for (const auto& p : paths) std::printf("%s\n", p.c_str());
  if (!common.quiet)
    std::fprintf(stderr, "morphcl: %d frames of %d vertices on %s in %.3f s, peak RSS %.0f MiB\n", n_frames,
                 topology.n_vertices(), backend.describe().c_str(), seconds, peak_rss_mib());
  if (args.check) {
    const double tol = check_tolerance > 0      ? check_tolerance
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
  std::vector<Shape> shapes = read_shapes(inputs, host_threads());
  check_correspondence(shapes);
  return shapes;
}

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

}  // namespace morphcl::cli
