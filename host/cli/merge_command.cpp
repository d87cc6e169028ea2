// morphcl merge: the shard files that `--shard I/N` runs wrote for a single-file output, joined into that file.
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli/frame_command.hpp"
#include "morphcl/io/shard.hpp"

namespace morphcl::cli {
namespace {

struct MergeArgs {
  std::string output;
  std::vector<std::string> shards;
  bool remove = false;
};

int run_merge(const MergeArgs& args, const Common& common) {
  const std::vector<std::string> shards = args.shards.empty() ? find_shards(args.output) : args.shards;
  if (shards.empty())
    throw Error(Exit::no_input, "no shards of " + args.output + " found (" + args.output +
                                    ".shard-I-of-N, written by runs with --shard I/N and -o " + args.output + ")");
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t bytes = 0;
  try {
    bytes = merge_shards(args.output, shards, [] { return stop_requested(); });
  } catch (const StopRequested&) {
    std::fprintf(stderr, "morphcl: merge stopped by a signal: nothing was written; the shards are kept\n");
    throw Interrupted{stop_signal()};
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%s\n", args.output.c_str());
  if (args.remove)
    for (const auto& shard : shards)
      if (std::remove(shard.c_str()) != 0) std::fprintf(stderr, "morphcl: warning: cannot remove %s\n", shard.c_str());
  if (!common.quiet)
    std::fprintf(stderr, "morphcl: merged %zu shards (%.1f MiB of frames) in %.3f s%s\n", shards.size(),
                 static_cast<double>(bytes) / (1 << 20), seconds, args.remove ? "; the shards are removed" : "");
  return 0;
}

}  // namespace

Command add_merge_command(CLI::App& app, Common& common) {
  auto args = std::make_shared<MergeArgs>();
  CLI::App* sub = app.add_subcommand(
      "merge", "join the shard files of --shard runs into the single file (pc2, npy, mdd, usda, glb) one run writes");
  sub->add_option("output", args->output, "the file to write, as the runs' -o named it (e.g. frames.pc2)")
      ->required();
  sub->add_option("shards", args->shards, "the shard files, in any order (default: OUTPUT.shard-*-of-* beside it)");
  sub->add_flag("--remove", args->remove, "remove the shards once the output is in place");
  sub->add_flag("-q,--quiet", common.quiet, "print nothing but errors");
  return {sub, [args, &common] { return run_merge(*args, common); }};
}

}  // namespace morphcl::cli
