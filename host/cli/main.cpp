// The morphcl command line: one command per method (cli/<method>_command.cpp, sharing cli/frame_command.cpp),
// and the commands that make no frames of a method: devices, merge (cli/merge_command.cpp), info, demo, figure.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "cli/demo.hpp"
#include "cli/figure.hpp"
#include "cli/frame_command.hpp"
#include "cli/info_cli.hpp"
#include "cli/preview_cli.hpp"
#include "cli/ranks.hpp"
#include "morphcl/io/shard.hpp"
#include "morphcl/error.hpp"
#include "morphcl/runtime/device.hpp"

namespace {

using namespace morphcl;
using namespace morphcl::cli;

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

Command add_devices_command(CLI::App& app) {
  return {app.add_subcommand("devices", "list OpenCL platforms and devices"), [] { return run_devices(); }};
}

Command add_demo_command(CLI::App& app, Common& common) {
  auto dir = std::make_shared<std::string>("morphcl-demo");
  CLI::App* sub = app.add_subcommand("demo", "every method on built-in shapes; writes frames to ./morphcl-demo");
  sub->add_option("-o,--output", *dir, "folder for the demo's frames");
  add_common(*sub, common);
  return {sub, [dir, &common] {
            const Backend backend = open_backend(common);
            run_demo(backend, *dir, std::cout, write_cli_preview);
            const auto figure = write_triangle_figure(*dir + "/figure-4-4");
            const auto arm = write_arm_figure(*dir + "/figure-arm");
            std::cout << "  figures          the chapter's Figure 4.4 (one triangle, four interpolations); the arm, "
                         "intrinsic vs linear\n                   -> "
                      << figure[0] << ", " << figure[1] << ", " << arm[0] << ", " << arm[1] << "\n";
            return 0;
          }};
}

Command add_info_command(CLI::App& app) {
  struct InfoArgs {
    std::vector<std::string> inputs;
    int n_frames = 100;
    bool json = false;
  };
  auto args = std::make_shared<InfoArgs>();
  CLI::App* sub =
      app.add_subcommand("info", "shapes: counts, extent, topology, defects, correspondence, memory of a run");
  sub->add_option("shapes", args->inputs, "shapes: .obj .off .ply (meshes, skeletons), .msh .mesh .node/.ele .vtu (tetrahedral meshes), .txt .xy (polygons)")
      ->required()
      ->expected(1, 1 << 20);
  sub->add_option("-n,--count", args->n_frames, "frames of the run to size (default 100)")
      ->check(kDecimal)
      ->check(CLI::Range(1, 100000000));
  sub->add_flag("--json", args->json, "one JSON document instead of text");
  return {sub, [args] { return run_info(args->inputs, args->n_frames, args->json, stdout); }};
}

Command add_figure_command(CLI::App& app) {
  auto name = std::make_shared<std::string>();
  auto stem = std::make_shared<std::string>("figure-4-4");
  CLI::App* sub = app.add_subcommand("figure", "draw a figure of the chapter as SVG and PNG");
  sub->add_option("name", *name,
                  "triangle: Figure 4.4, one triangle by four interpolations; arm: intrinsic vs linear, a bent arm")
      ->required();
  sub->add_option("-o,--output", *stem, "output name without extension (writes NAME.svg and NAME.png)");
  return {sub, [name, stem] {
            if (*name != "triangle" && *name != "arm")
              throw Error(Exit::usage, "unknown figure '" + *name + "' (known: triangle, arm)");
            for (const auto& path : *name == "triangle" ? write_triangle_figure(*stem) : write_arm_figure(*stem))
              std::printf("%s\n", path.c_str());
            return 0;
          }};
}

// Under mpirun with several ranks: every rank makes its shard of the frames (a single file's rank writes a shard
// file), the ranks agree on the outcome, and rank 0 merges the shard files into the output once all have succeeded.
// An error on one rank stops the others at their next block; rank 0 reports it, and every rank exits with its code.
int finish_ranks(int code, const std::string& message, bool stopped_by_peer, const Common& common,
                 std::chrono::steady_clock::time_point start) {
  const Outcome outcome = agree_outcome(code, message, stopped_by_peer);
  if (outcome.code != 0) {
    if (ranks().rank == 0) std::fprintf(stderr, "morphcl: error: %s\n", outcome.message.c_str());
    return outcome.code;
  }
  int merged = 0;
  const RankRun& run = rank_run();
  if (ranks().rank == 0) {
    try {
      if (!run.single_file.empty()) {
        std::vector<std::string> shards;
        for (int i = 1; i <= ranks().size; ++i) shards.push_back(shard_path(run.single_file, i, ranks().size));
        merge_shards(run.single_file, shards);
        for (const auto& shard : shards) std::remove(shard.c_str());
        std::printf("%s\n", run.single_file.c_str());
      }
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (!common.quiet)
        std::fprintf(stderr, "morphcl: %d ranks made %d frames in %.3f s%s\n", ranks().size, run.n_frames, seconds,
                     run.single_file.empty() ? "" : (", merged into " + run.single_file).c_str());
    } catch (const Error& e) {
      std::fprintf(stderr, "morphcl: error: %s\n", e.what());
      merged = e.exit_code();
    }
  }
  return share_rank0_code(merged);
}

int run_command_line(int argc, char** argv) {
  CLI::App app{"morphcl: in-between frames of corresponding shapes, on OpenCL devices, checked against an Eigen reference"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Print this help with every command's options, and exit");
  app.set_version_flag("--version", std::string("morphcl 0.1.0") + (built_with_mpi() ? " (MPI)" : ""));

  Common common;
  // In the order of --help.
  std::vector<Command> commands = {
      add_devices_command(app),        add_demo_command(app, common),
      add_linear_command(app, common), add_affine_command(app, common),
      add_intrinsic_command(app, common), add_differential_command(app, common),
      add_arap_command(app, common),   add_merge_command(app, common),
      add_info_command(app),
      add_figure_command(app),
  };
  for (std::size_t k = 2; k <= 6; ++k) commands[k].makes_frames = true;  // linear .. arap

  const bool several = ranks().size > 1;
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return ranks().rank == 0 ? app.exit(e) : 0;
  } catch (const CLI::CallForAllHelp& e) {
    return ranks().rank == 0 ? app.exit(e) : 0;
  } catch (const CLI::CallForVersion& e) {
    return ranks().rank == 0 ? app.exit(e) : 0;
  } catch (const CLI::ParseError& e) {
    if (ranks().rank == 0) app.exit(e);
    return static_cast<int>(Exit::usage);
  }

  set_run_key(common, argc, argv);
  install_stop_handlers();
  const Command* chosen = nullptr;
  for (const Command& command : commands)
    if (*command.app) chosen = &command;
  if (!chosen) return static_cast<int>(Exit::usage);
  if (several && !chosen->makes_frames) {
    // A command without frames of a method runs once, on rank 0.
    if (ranks().rank != 0) return share_rank0_code(0);
  } else if (several) {
    common.rank_shard = std::to_string(ranks().rank + 1) + "/" + std::to_string(ranks().size);
    if (ranks().rank != 0) common.quiet = true;  // progress and the summary come from rank 0
  }
  const auto start = std::chrono::steady_clock::now();
  int code = 0;
  std::string message;
  bool stopped_by_peer = false, interrupted = false;
  try {
    code = chosen->run();
  } catch (const Interrupted& stop) {
    code = 128 + stop.signal;  // what a shell reports for a process ended by the signal: 130, 143
    message = "stopped by a signal";  // it said what it kept
    interrupted = true;
  } catch (const PeerFailed&) {
    stopped_by_peer = true;
    code = static_cast<int>(Exit::software);
  } catch (const Error& e) {
    code = e.exit_code();
    message = e.what();
  } catch (const std::bad_alloc&) {
    code = static_cast<int>(Exit::software);
    message = "out of memory";
  } catch (const std::exception& e) {
    code = static_cast<int>(Exit::software);
    message = std::string("internal error: ") + e.what();
  }
  if (several && chosen->makes_frames) return finish_ranks(code, message, stopped_by_peer, common, start);
  if (!message.empty() && !interrupted) {
    if (message.rfind("internal error: ", 0) == 0) std::fprintf(stderr, "morphcl: %s\n", message.c_str());
    else std::fprintf(stderr, "morphcl: error: %s\n", message.c_str());
  }
  return several ? share_rank0_code(code) : code;  // a command without frames: rank 0's outcome for every rank
}

}  // namespace

int main(int argc, char** argv) {
  start_ranks(argc, argv);
  const int code = run_command_line(argc, argv);
  end_ranks();
  return code;
}
