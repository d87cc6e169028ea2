// FrameWriter: checks the blocks, names the files, writes each under a temporary name and renames it once complete,
// claims the output for the run and resumes single files. The bytes of each format come from its FormatWriter
// (format_writer.hpp), in the format's own file.
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "io/format_writer.hpp"
#include "io/output_file.hpp"
#include "morphcl/io/io.hpp"
#include "morphcl/io/shard.hpp"
#include "morphcl/tet.hpp"

namespace morphcl {
namespace {

/// Each format's writer. A table here rather than formats that register themselves from their own files: a static
/// library links only the objects that something refers to, so a self-registered format could silently drop out.
struct FormatEntry {
  FrameFormat format;
  detail::MakeFormatWriter make;
};
constexpr FormatEntry kFormats[] = {
    {FrameFormat::obj, detail::make_obj_writer},   {FrameFormat::ply, detail::make_ply_writer},
    {FrameFormat::off, detail::make_off_writer},   {FrameFormat::polygon, detail::make_polygon_writer},
    {FrameFormat::npy, detail::make_npy_writer},   {FrameFormat::svg, detail::make_svg_writer},
    {FrameFormat::pc2, detail::make_pc2_writer},   {FrameFormat::mdd, detail::make_mdd_writer},
    {FrameFormat::glb, detail::make_glb_writer},   {FrameFormat::usda, detail::make_usda_writer},
    {FrameFormat::vtu, detail::make_vtu_writer},   {FrameFormat::msh, detail::make_msh_writer},
};

std::unique_ptr<detail::FormatWriter> make_format_writer(const detail::FrameOutput& output) {
  for (const FormatEntry& entry : kFormats)
    if (entry.format == output.spec.format) return entry.make(output);
  detail::writer_misuse("no writer for the format");
}

}  // namespace

struct FrameWriter::State : detail::FrameOutput {
  int next_frame = 0;
  bool finished = false;
  std::vector<std::string> written;  ///< frames renamed into place, in order
  detail::OutputClaim claim;         ///< held from the constructor until the writer is destroyed
  detail::OutFile single;            ///< the file of a single-file format
  bool resumable = false;            ///< the single file is <pattern>.partial, kept when the writer ends early
  bool header_present = false;       ///< resumed: the .partial file's header is already written
  std::unique_ptr<detail::FormatWriter> format;  ///< the bytes of spec.format

  ~State() {
    if (resumable && !finished) single.keep();
  }

  /// Removes the temporaries that a run with `token` (which no longer runs) left among this writer's outputs.
  void remove_stale_parts(const std::string& token) const {
    if (token.empty() || token == detail::run_token()) return;
    if (is_single_file(spec.format)) {
      std::remove(detail::part_name(spec.pattern, token).c_str());
      return;
    }
    for (int k = 0; k < n_frames; ++k) std::remove(detail::part_name(frame_path(spec, global(k)), token).c_str());
  }

  [[noreturn]] static void misuse(const std::string& what) { detail::writer_misuse(what); }

  void write_frame_file(const FrameBlock& block, int f) {
    const int frame = global(block.first_frame + f);
    const std::string final_path = frame_path(spec, frame);
    if (is_single_file(spec.format))
      misuse(std::string("a ") + extension_of(spec.format) + " output is not a sequence of files");
    detail::OutFile out;
    out.create(detail::part_name(final_path, detail::run_token()));
    detail::FrameFile file(out);
    format->write_frame(file, block, f);
    file.flush(true);
    // Final at once: an interrupted run keeps every frame it finished, and --no-overwrite continues from there.
    out.commit(final_path);
    written.push_back(final_path);
  }
};

FrameWriter::FrameWriter(OutputSpec spec, const Shape& topology, int n_frames) {
  auto state = std::make_unique<State>();
  if (n_frames < 0) State::misuse("negative frame count");
  detail::check_shape_format(topology, spec.format);
  if (spec.normals && !carries_normals(spec.format))
    throw Error(Exit::usage, std::string(extension_of(spec.format)) +
                                 " files carry no normals: normals (--normals) need obj, ply or glb");
  if (spec.normals && topology.is_skeleton())
    throw Error(Exit::usage, (topology.source.empty() ? std::string("the shape") : topology.source) +
                                 " is a skeleton: vertex normals need faces, and it has none");
  if (!spec.frames.empty()) {
    if (static_cast<int>(spec.frames.size()) != n_frames)
      State::misuse("spec.frames lists " + std::to_string(spec.frames.size()) + " frames for a writer of " +
                    std::to_string(n_frames));
    for (std::size_t k = 0; k < spec.frames.size(); ++k)
      if (spec.frames[k] < 0 || (k > 0 && spec.frames[k] <= spec.frames[k - 1]))
        State::misuse("spec.frames must increase from 0 or more");
  }
  if (!(spec.fps > 0.0) || !std::isfinite(spec.fps)) throw Error(Exit::usage, "the frame rate must be positive");
  state->spec = std::move(spec);
  // USDA shows a tetrahedral mesh as the Mesh of its surface. The faces are made here, not by the USDA writer, so
  // that a shard file records them and its merge writes the same file.
  state->faces = topology.is_tet_mesh() && state->spec.format == FrameFormat::usda ? boundary_faces(topology.T)
                                                                                    : topology.F;
  state->segments = topology.E;
  state->tets = topology.T;
  state->n_vertices = topology.n_vertices();
  state->dim = topology.dim();
  state->n_frames = n_frames;
  const bool shard = state->spec.shard.count > 0 && is_single_file(state->spec.format);
  state->format = shard ? detail::make_shard_writer(*state) : make_format_writer(*state);
  // One run per output at a time: a second run stops here, before writing anything.
  // A sequence's shards share its folder and write different frames: each claims its own part, so that the shards
  // of a job array run at once; two runs of one shard still exclude each other.
  const std::string claimed = state->spec.shard.count > 0 && !shard
                                  ? shard_path(state->spec.pattern, state->spec.shard.index, state->spec.shard.count)
                                  : state->spec.pattern;
  state->remove_stale_parts(state->claim.take(claimed));
  if (!shard && is_single_file(state->spec.format) && is_resumable(state->spec.format) &&
      !state->spec.resume_key.empty()) {
    State& st = *state;
    const int keep = st.spec.resume_frames;
    if (keep < 0 || keep > n_frames) State::misuse("resume_frames outside the run");
    const std::string partial = st.spec.pattern + ".partial";
    st.resumable = true;
    st.header_present = keep > 0;
    const std::uint64_t frame_bytes = st.spec.format == FrameFormat::npy
                                          ? 0  // NPY: from the header's length, read below
                                          : 12ull * static_cast<std::uint64_t>(st.n_vertices);
    std::uint64_t header = 0;
    if (st.spec.format == FrameFormat::pc2) header = 32;
    if (st.spec.format == FrameFormat::mdd) header = 8 + 4ull * static_cast<std::uint64_t>(n_frames);
    std::uint64_t per_frame = frame_bytes;
    if (st.spec.format == FrameFormat::npy && keep > 0) {
      const ResumeState found = find_resumable(st.spec, topology, n_frames, st.spec.resume_precision);
      if (!found.problem.empty() || found.frames < keep)
        throw Error(Exit::data, partial + ": cannot continue it: " +
                                    (found.problem.empty() ? std::string("it holds fewer frames") : found.problem));
      header = found.header_bytes;
      per_frame = found.frame_bytes;
    }
    st.single.open_existing(partial, keep > 0, header + per_frame * static_cast<std::uint64_t>(keep));
    if (keep > 0) {
      st.next_frame = keep;
    } else {
      // The key goes beside the file: a later run continues only a file of the same inputs and options.
      const std::string key_path = partial + ".key";
      std::FILE* key = std::fopen(key_path.c_str(), "wb");
      if (!key || std::fputs((st.spec.resume_key + "\n").c_str(), key) < 0 || std::fclose(key) != 0)
        throw Error(Exit::cant_create, "cannot write " + key_path + ": " + std::strerror(errno));
    }
    st.format->start(st.single, st.header_present);
  } else if (is_single_file(state->spec.format)) {
    state->single.create(detail::part_name(state->spec.pattern, detail::run_token()));
    state->format->start(state->single, state->header_present);
  }
  state_ = std::move(state);
}

FrameWriter::~FrameWriter() = default;

void FrameWriter::write(const FrameBlock& block) {
  State& s = *state_;
  if (s.finished) State::misuse("write() after finish()");
  if ((block.f32 == nullptr) == (block.f64 == nullptr)) State::misuse("a block needs exactly one of f32 and f64");
  if (block.n_vertices != s.n_vertices || block.dim != s.dim) {
    State::misuse("a block of " + std::to_string(block.n_vertices) + " vertices in " + std::to_string(block.dim) +
                  "-D, expected " + std::to_string(s.n_vertices) + " in " + std::to_string(s.dim) + "-D");
  }
  if (block.first_frame != s.next_frame || block.n_frames < 0 || block.n_frames > s.n_frames - s.next_frame) {
    State::misuse("a block of frames " + std::to_string(block.first_frame) + ".." +
                  std::to_string(block.first_frame + block.n_frames - 1) + ", expected it to start at frame " +
                  std::to_string(s.next_frame) + " of " + std::to_string(s.n_frames));
  }
  if (s.spec.normals && (block.f32 ? block.normals_f32 == nullptr : block.normals_f64 == nullptr))
    State::misuse("normals were asked for, but a block has none in its precision");
  const auto check_stop = [&] {
    if (s.spec.stop && s.spec.stop()) throw StopRequested();
  };
  if (is_single_file(s.spec.format)) {
    check_stop();
    s.format->append(s.single, block);
  } else {
    for (int f = 0; f < block.n_frames; ++f) {
      check_stop();
      s.write_frame_file(block, f);
      ++s.next_frame;
    }
    return;
  }
  s.next_frame += block.n_frames;
}

std::vector<std::string> FrameWriter::finish() {
  State& s = *state_;
  if (s.finished) return s.written;
  s.finished = true;
  // The claim ends with finish(), once the output is in place (or is known incomplete).
  struct Release {
    detail::OutputClaim& claim;
    ~Release() { claim.release(); }
  } release{s.claim};
  const bool complete = s.next_frame == s.n_frames;
  const std::string missing =
      "only " + std::to_string(s.next_frame) + " of " + std::to_string(s.n_frames) + " frames were computed";

  if (is_single_file(s.spec.format)) {
    if (!complete) {
      if (s.resumable) {
        s.single.keep();
        throw Error(Exit::io, s.spec.pattern + ": " + missing + "; they are kept in " + s.spec.pattern +
                                  ".partial, which --resume continues");
      }
      s.single.discard();
      throw Error(Exit::io, s.spec.pattern + ": " + missing + "; nothing was written");
    }
    s.format->finish(s.single);
    s.single.commit(s.spec.pattern);
    if (s.resumable) std::remove((s.spec.pattern + ".partial.key").c_str());
    s.written.push_back(s.spec.pattern);
    return s.written;
  }

  if (!complete) {
    throw Error(Exit::io, missing + ": the first " + std::to_string(s.written.size()) +
                              " frames were written, the others are missing");
  }
  return s.written;
}

}  // namespace morphcl
