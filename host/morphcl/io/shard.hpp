#pragma once
// Shards: a run's frames split into contiguous parts that separate processes (render-farm tasks, job-array
// elements) compute apart. A sequence's shard writes its frames into the shared folder under their numbers in the
// whole run; a single file's shard writes a shard file that records which run and which frames it holds, and
// merge_shards joins the shards into the file one process would have written, byte for byte.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "morphcl/frames.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl {

/// Shard `index` (1-based) of `count` of a run of n_selected frames: positions [first, first + n_frames) of the
/// run's selection, first = floor(n_selected (index - 1) / count). The parts are contiguous, in order, cover every
/// frame once, and differ in size by at most one. Error(usage) unless 1 <= index <= count <= n_selected.
struct ShardRange {
  int first = 0;
  int n_frames = 0;
};
ShardRange shard_range(int n_selected, int index, int count);

/// "I/N" in decimal digits with 1 <= I <= N, e.g. "3/16"; Error(usage) naming the text otherwise.
void parse_shard(const std::string& text, int& index, int& count);

/// The shard file of shard index of count of a single-file output: "<output>.shard-I-of-N", I zero-padded to N's
/// digits (frames.pc2.shard-03-of-16), so that a listing sorts them in order.
std::string shard_path(const std::string& output, int index, int count);

/// The spec that writes shard index of count of `whole` (a single-file output; whole.frames lists the run's
/// selection, global and increasing, or is empty for every one of n_total frames): the writer gets the shard's
/// frames (spec.frames is set to them), writes them to shard_path(whole.pattern, ...) whole or not at all, and
/// records `run_key` (what names the run: its inputs and options), the format, the run's selection, the topology
/// and the precision of the blocks (of the first; all must have it). Error(usage) for a sequence format or a bad
/// range.
OutputSpec shard_spec(const OutputSpec& whole, int n_total, int index, int count, const std::string& run_key);

/// What a shard file says of itself, read and checked by read_shard_info.
struct ShardInfo {
  std::string path;
  int index = 0, count = 0;  ///< shard index (1-based) of count
  std::string key;           ///< the run's key
  FrameFormat format = FrameFormat::npy;
  Precision precision = Precision::f32;
  int n_vertices = 0, dim = 3;
  bool normals = false;
  double fps = 24.0;
  int n_total = 0;               ///< frames of the whole run
  std::vector<int> run_frames;   ///< the run's selection (global, 0-based, increasing)
  int first = 0, n_frames = 0;   ///< the shard's frames: run_frames[first, first + n_frames)
  Eigen::MatrixXi faces;         ///< #F by 3
  std::uint64_t data_offset = 0; ///< where the shard's first frame starts
  std::uint64_t frame_bytes = 0; ///< bytes of one frame (positions, then normals)
};

/// Reads and checks a shard file's header and size: Error(no_input) when it cannot be read, Error(data) naming the
/// file and byte for one that is not a shard, is damaged, or is truncated or longer than its frames.
ShardInfo read_shard_info(const std::string& path);

/// The files beside `output` named like its shards (<output>.shard-*-of-*), sorted; none found: empty.
std::vector<std::string> find_shards(const std::string& output);

/// Joins `shards` (in any order) into `output`, written under a temporary name and renamed once complete: the
/// bytes one process writes for the run. Before writing anything it checks that the shards are of one run (the same
/// key, format, selection, topology and precision), that each shard of 1..count is there exactly once and holds its
/// range, and that `output` names the shards' format (a file of another extension is Error(usage)). A missing shard
/// is Error(no_input) naming its expected file; a duplicated, foreign, damaged or truncated one Error(data) naming
/// it. `stop`, asked before each block, ends the merge with StopRequested and nothing written. Returns the bytes
/// of frames read.
std::uint64_t merge_shards(const std::string& output, const std::vector<std::string>& shards,
                           const std::function<bool()>& stop = {});

}  // namespace morphcl
