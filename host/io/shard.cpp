// Shards of a single-file output: the shard file's writer (a FormatWriter that FrameWriter uses in place of the
// format's own when the spec names a shard), its reader, and the merge that joins the shards into the file one
// process would have written.
//
// A shard file, little-endian: char[16] "morphcl shard 1\n", uint64 header bytes (where the frames start), then
// uint32 words: index, count, the key's length and its bytes, the format's extension's length and its bytes,
// bytes per value (4 float, 8 double), vertices, dim, normals (0 or 1); a float64 fps; uint32 frames of the whole
// run, the run's selection as arithmetic runs (a count, then start, step and length of each), the shard's first
// position in the selection and its frame count, the face count and 3 corners per face. The frames follow, each
// its positions (vertices x dim values) and then, with normals, its normals (vertices x 3), in the blocks'
// precision: the values the format's writer gets, so that merging gives the same bytes.
#include "morphcl/io/shard.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <future>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "io/encode.hpp"
#include "io/format_writer.hpp"
#include "io/parse.hpp"

namespace morphcl {
namespace {

constexpr char kMagic[] = "morphcl shard 1\n";
constexpr std::size_t kMagicBytes = 16;
constexpr std::uint64_t kMaxHeaderBytes = std::uint64_t(1) << 31;
constexpr int kMaxFrames = 100000000;  // the command line's largest run

void append_u32(std::string& out, std::uint64_t value) {
  const auto word = static_cast<std::uint32_t>(value);
  detail::append_little_endian(out, &word, 1);
}
void append_text(std::string& out, const std::string& text) {
  append_u32(out, text.size());
  out += text;
}

/// The selection as arithmetic runs (start, step, length): one run for a whole run or an evenly spaced --frames.
std::vector<std::uint32_t> frame_runs(const std::vector<int>& frames) {
  std::vector<std::uint32_t> runs;
  std::size_t k = 0;
  while (k < frames.size()) {
    const int start = frames[k];
    const int step = k + 1 < frames.size() ? frames[k + 1] - start : 1;
    std::size_t end = k + 1;
    while (end < frames.size() && frames[end] - frames[end - 1] == step) ++end;
    runs.insert(runs.end(), {static_cast<std::uint32_t>(start), static_cast<std::uint32_t>(step),
                             static_cast<std::uint32_t>(end - k)});
    k = end;
  }
  return runs;
}

std::string shard_header(const detail::FrameOutput& o, Precision precision) {
  const OutputSpec::Shard& shard = o.spec.shard;
  std::string h(kMagic, kMagicBytes);
  const std::uint64_t placeholder = 0;
  detail::append_little_endian(h, &placeholder, 1);
  append_u32(h, static_cast<std::uint32_t>(shard.index));
  append_u32(h, static_cast<std::uint32_t>(shard.count));
  append_text(h, shard.key);
  append_text(h, extension_of(o.spec.format));
  append_u32(h, precision == Precision::f64 ? 8 : 4);
  append_u32(h, static_cast<std::uint32_t>(o.n_vertices));
  append_u32(h, static_cast<std::uint32_t>(o.dim));
  append_u32(h, o.spec.normals ? 1 : 0);
  detail::append_little_endian(h, &o.spec.fps, 1);
  append_u32(h, static_cast<std::uint32_t>(shard.n_total));
  const std::vector<std::uint32_t> runs = frame_runs(shard.run_frames);
  append_u32(h, runs.size() / 3);
  detail::append_little_endian(h, runs.data(), runs.size());
  append_u32(h, static_cast<std::uint32_t>(shard.first));
  append_u32(h, static_cast<std::uint32_t>(o.n_frames));
  append_u32(h, static_cast<std::uint32_t>(o.faces.rows()));
  for (Eigen::Index t = 0; t < o.faces.rows(); ++t)
    for (int c = 0; c < 3; ++c) append_u32(h, static_cast<std::uint32_t>(o.faces(t, c)));
  const std::uint64_t bytes = h.size();
  std::string size_bytes;
  detail::append_little_endian(size_bytes, &bytes, 1);
  h.replace(kMagicBytes, 8, size_bytes);
  return h;
}

class ShardWriter : public detail::FormatWriter {
 public:
  using FormatWriter::FormatWriter;

  void append(detail::OutFile& file, const FrameBlock& block) override {
    // The header waits for the first block, whose precision it records (a method may hand over double frames on a
    // float device, as NPY's writer allows).
    if (!started_) {
      file.write(shard_header(output_, block.precision()));
      precision_ = block.precision();
      started_ = true;
    } else if (block.precision() != precision_) {
      detail::writer_misuse("blocks of one shard must all have the same precision");
    }
    if (!output_.spec.normals && detail::host_is_little_endian()) {
      const std::size_t n = static_cast<std::size_t>(block.n_frames) * block.values_per_frame();
      if (block.f32) file.write(block.f32, n * sizeof(float));
      else file.write(block.f64, n * sizeof(double));
      return;
    }
    const std::size_t positions = block.values_per_frame();
    const std::size_t normals = output_.spec.normals ? static_cast<std::size_t>(block.n_vertices) * 3 : 0;
    std::string bytes;
    for (int f = 0; f < block.n_frames; ++f) {
      bytes.clear();
      const auto k = static_cast<std::size_t>(f);
      if (block.f32) {
        detail::append_little_endian(bytes, block.f32 + k * positions, positions);
        if (normals) detail::append_little_endian(bytes, block.normals_f32 + k * normals, normals);
      } else {
        detail::append_little_endian(bytes, block.f64 + k * positions, positions);
        if (normals) detail::append_little_endian(bytes, block.normals_f64 + k * normals, normals);
      }
      file.write(bytes);
    }
  }

 private:
  bool started_ = false;
  Precision precision_ = Precision::f32;
};

/// The words of a shard's header, each read with what it is for the message of a damaged file.
class HeaderReader {
 public:
  HeaderReader(const std::string& path, const std::string& bytes) : path_(path), bytes_(bytes) {}

  std::uint64_t u32(const std::string& what, std::uint64_t low, std::uint64_t high) {
    const std::size_t at = pos_;
    std::uint32_t value = 0;
    take(&value, 4, what);
    if (!detail::host_is_little_endian()) value = __builtin_bswap32(value);
    if (value < low || value > high)
      detail::fail_at_byte(path_, at, what + " is " + std::to_string(value) + ", expected " + std::to_string(low) +
                                          " to " + std::to_string(high));
    return value;
  }
  /// n words, each in [0, high], into out: the faces' corners, read at memcpy speed.
  void u32s(const std::string& what, std::uint64_t high, std::uint32_t* out, std::size_t n) {
    const std::size_t at = pos_;
    take(out, 4 * n, what);
    if (!detail::host_is_little_endian())
      for (std::size_t k = 0; k < n; ++k) out[k] = __builtin_bswap32(out[k]);
    for (std::size_t k = 0; k < n; ++k)
      if (out[k] > high)
        detail::fail_at_byte(path_, at + 4 * k, what + " is " + std::to_string(out[k]) + ", expected 0 to " +
                                                    std::to_string(high));
  }
  double f64(const std::string& what) {
    std::uint64_t bits = 0;
    take(&bits, 8, what);
    if (!detail::host_is_little_endian()) bits = __builtin_bswap64(bits);
    double value = 0;
    std::memcpy(&value, &bits, 8);
    return value;
  }
  std::string text(const std::string& what, std::size_t longest) {
    const auto n = static_cast<std::size_t>(u32(what + "'s length", 0, longest));
    std::string out(n, '\0');
    take(out.data(), n, what);
    return out;
  }
  std::size_t position() const { return pos_; }
  std::size_t remaining() const { return bytes_.size() - pos_; }

 private:
  void take(void* out, std::size_t n, const std::string& what) {
    if (bytes_.size() - pos_ < n) detail::fail_at_byte(path_, pos_, "the header ends before " + what);
    if (n > 0) std::memcpy(out, bytes_.data() + pos_, n);  // out may be null for nothing (no faces)
    pos_ += n;
  }

  const std::string& path_;
  const std::string& bytes_;
  std::size_t pos_ = kMagicBytes + 8;
};

struct CloseFile {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, CloseFile>;

File open_for_reading(const std::string& path) {
  File file(std::fopen(path.c_str(), "rb"));
  if (!file) throw Error(Exit::no_input, "cannot open " + path + ": " + std::strerror(errno));
  return file;
}

/// Reads exactly n bytes at the file's position, or Error(data) for a file that ends before them.
void read_exactly(std::FILE* file, const std::string& path, void* out, std::size_t n, std::uint64_t at,
                  const std::string& what) {
  if (std::fread(out, 1, n, file) != n) {
    if (std::ferror(file)) throw Error(Exit::io, "cannot read " + path + ": " + std::strerror(errno));
    detail::fail_at_byte(path, static_cast<std::size_t>(at), "the file ends before " + what);
  }
}

std::string same_path_key(const std::string& path) {
  std::error_code ec;
  const auto canonical = std::filesystem::weakly_canonical(path, ec);
  return ec ? path : canonical.string();
}

}  // namespace

namespace detail {
std::unique_ptr<FormatWriter> make_shard_writer(const FrameOutput& output) {
  return std::make_unique<ShardWriter>(output);
}
}  // namespace detail

ShardRange shard_range(int n_selected, int index, int count) {
  if (count < 1 || index < 1 || index > count)
    throw Error(Exit::usage, "shard " + std::to_string(index) + " of " + std::to_string(count) +
                                 ": expected 1 <= I <= N");
  if (count > n_selected)
    throw Error(Exit::usage, "shard " + std::to_string(index) + " of " + std::to_string(count) + ": the run has " +
                                 std::to_string(n_selected) + " frame" + (n_selected == 1 ? "" : "s") +
                                 ", so at most " + std::to_string(n_selected) + " shard" +
                                 (n_selected == 1 ? "" : "s"));
  const auto at = [&](int k) {
    return static_cast<int>(static_cast<long long>(n_selected) * k / count);
  };
  // Shard k starts at position floor(S (k - 1) / N): contiguous, in order, sizes differing by at most one.
  return {at(index - 1), at(index) - at(index - 1)};
}

void parse_shard(const std::string& text, int& index, int& count) {
  const std::size_t slash = text.find('/');
  const auto decimal = [](const std::string& part) {
    return !part.empty() && part.size() <= 9 && part.find_first_not_of("0123456789") == std::string::npos;
  };
  const std::string i = slash == std::string::npos ? "" : text.substr(0, slash);
  const std::string n = slash == std::string::npos ? "" : text.substr(slash + 1);
  if (!decimal(i) || !decimal(n) || std::stoi(i) < 1 || std::stoi(i) > std::stoi(n))
    throw Error(Exit::usage, "--shard '" + text +
                                 "': expected I/N in decimal digits with 1 <= I <= N, e.g. 3/16 (shard 3 of 16)");
  index = std::stoi(i);
  count = std::stoi(n);
}

std::string shard_path(const std::string& output, int index, int count) {
  const std::string n = std::to_string(count);
  std::string i = std::to_string(index);
  if (i.size() < n.size()) i.insert(0, n.size() - i.size(), '0');
  return output + ".shard-" + i + "-of-" + n;
}

OutputSpec shard_spec(const OutputSpec& whole, int n_total, int index, int count, const std::string& run_key) {
  if (!is_single_file(whole.format))
    throw Error(Exit::usage, std::string("a ") + extension_of(whole.format) +
                                 " sequence needs no shard files: its frames go into the folder under their numbers");
  std::vector<int> run = whole.frames;
  if (run.empty())
    for (int k = 0; k < n_total; ++k) run.push_back(k);
  const ShardRange range = shard_range(static_cast<int>(run.size()), index, count);
  OutputSpec spec = whole;
  spec.pattern = shard_path(whole.pattern, index, count);
  spec.frames.assign(run.begin() + range.first, run.begin() + range.first + range.n_frames);
  spec.resume_key.clear();
  spec.resume_frames = 0;
  spec.shard = {index, count, run_key, n_total, std::move(run), range.first};
  return spec;
}

ShardInfo read_shard_info(const std::string& path) {
  const File file = open_for_reading(path);
  struct stat st {};
  if (fstat(fileno(file.get()), &st) != 0) throw Error(Exit::no_input, "cannot stat " + path);
  if (!S_ISREG(st.st_mode)) throw Error(Exit::no_input, path + " is not a file");
  const auto file_bytes = static_cast<std::uint64_t>(st.st_size);
  std::string header(kMagicBytes + 8, '\0');
  if (file_bytes < header.size() || std::fread(header.data(), 1, header.size(), file.get()) != header.size() ||
      header.compare(0, kMagicBytes, kMagic, kMagicBytes) != 0)
    detail::fail_at_byte(path, 0, "not a morphcl shard: expected it to start with \"morphcl shard 1\" and a line end");
  std::uint64_t header_bytes = 0;
  std::memcpy(&header_bytes, header.data() + kMagicBytes, 8);
  if (!detail::host_is_little_endian()) header_bytes = __builtin_bswap64(header_bytes);
  if (header_bytes < header.size() || header_bytes > kMaxHeaderBytes || header_bytes > file_bytes)
    detail::fail_at_byte(path, kMagicBytes, "a header of " + std::to_string(header_bytes) + " bytes in a file of " +
                                                std::to_string(file_bytes) + ": the shard is damaged or truncated");
  header.resize(static_cast<std::size_t>(header_bytes));
  read_exactly(file.get(), path, header.data() + kMagicBytes + 8, header.size() - kMagicBytes - 8, kMagicBytes + 8,
               "the end of its header");

  HeaderReader r(path, header);
  ShardInfo info;
  info.path = path;
  info.index = static_cast<int>(r.u32("the shard index", 1, kMaxFrames));
  info.count = static_cast<int>(r.u32("the shard count", static_cast<std::uint64_t>(info.index), kMaxFrames));
  info.key = r.text("the run's key", 1024);
  const std::size_t format_at = r.position();
  const std::string format = r.text("the format", 16);
  try {
    info.format = parse_frame_format(format);
  } catch (const Error&) {
    detail::fail_at_byte(path, format_at, "unknown format '" + format + "'");
  }
  if (!is_single_file(info.format)) detail::fail_at_byte(path, format_at, "a shard of a sequence format " + format);
  info.precision = r.u32("the bytes per value", 4, 8) == 8 ? Precision::f64 : Precision::f32;
  info.n_vertices = static_cast<int>(r.u32("the vertex count", 1, 1u << 30));
  info.dim = static_cast<int>(r.u32("the dimension", 2, 3));
  info.normals = r.u32("the normals flag", 0, 1) == 1;
  const std::size_t fps_at = r.position();
  info.fps = r.f64("the frame rate");
  if (!(info.fps > 0) || !std::isfinite(info.fps))
    detail::fail_at_byte(path, fps_at, "the frame rate must be a finite number > 0");
  info.n_total = static_cast<int>(r.u32("the run's frame count", 1, kMaxFrames));
  // Counts of what follows are bounded by the header's bytes before anything is allocated for them.
  const auto n_runs = r.u32("the selection's run count", 1,
                            std::min<std::uint64_t>(static_cast<std::uint64_t>(info.n_total), r.remaining() / 12));
  for (std::uint64_t k = 0; k < n_runs; ++k) {
    const std::size_t at = r.position();
    const auto start = r.u32("a run's first frame", 0, static_cast<std::uint64_t>(info.n_total - 1));
    const auto step = r.u32("a run's step", 1, static_cast<std::uint64_t>(info.n_total));
    const auto length = r.u32("a run's length", 1, static_cast<std::uint64_t>(info.n_total));
    if (!info.run_frames.empty() && static_cast<int>(start) <= info.run_frames.back())
      detail::fail_at_byte(path, at, "the selection's frames must increase");
    if (start + step * (length - 1) >= static_cast<std::uint64_t>(info.n_total))
      detail::fail_at_byte(path, at, "a run of the selection ends past the run's " + std::to_string(info.n_total) +
                                         " frames");
    for (std::uint64_t j = 0; j < length; ++j) info.run_frames.push_back(static_cast<int>(start + step * j));
  }
  const auto n_selected = static_cast<std::uint64_t>(info.run_frames.size());
  info.first = static_cast<int>(r.u32("the shard's first frame", 0, n_selected - 1));
  info.n_frames =
      static_cast<int>(r.u32("the shard's frame count", 1, n_selected - static_cast<std::uint64_t>(info.first)));
  const auto n_faces = r.u32("the face count", 0, r.remaining() / 12);
  std::vector<std::uint32_t> corners(static_cast<std::size_t>(n_faces) * 3);
  r.u32s("a corner", static_cast<std::uint64_t>(info.n_vertices - 1), corners.data(), corners.size());
  info.faces.resize(static_cast<Eigen::Index>(n_faces), 3);
  for (Eigen::Index t = 0; t < info.faces.rows(); ++t)
    for (int c = 0; c < 3; ++c) info.faces(t, c) = static_cast<int>(corners[static_cast<std::size_t>(t) * 3 + c]);
  if (r.position() != header.size())
    detail::fail_at_byte(path, r.position(), "the header says it ends at byte " + std::to_string(header.size()));
  info.data_offset = header_bytes;
  const std::uint64_t values = static_cast<std::uint64_t>(info.n_vertices) *
                               static_cast<std::uint64_t>(info.dim + (info.normals ? 3 : 0));
  info.frame_bytes = values * (info.precision == Precision::f64 ? 8 : 4);
  const std::uint64_t expected = header_bytes + info.frame_bytes * static_cast<std::uint64_t>(info.n_frames);
  if (file_bytes != expected)
    detail::fail_at_byte(path, static_cast<std::size_t>(std::min(file_bytes, expected)),
                         std::to_string(file_bytes) + " bytes, expected " + std::to_string(expected) + " for " +
                             std::to_string(info.n_frames) + " frames: the shard is " +
                             (file_bytes < expected ? "truncated" : "longer than its frames"));
  return info;
}

std::vector<std::string> find_shards(const std::string& output) {
  const std::filesystem::path out(output);
  const std::filesystem::path dir = out.has_parent_path() ? out.parent_path() : std::filesystem::path(".");
  const std::string prefix = out.filename().string() + ".shard-";
  std::vector<std::string> found;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string rest = name.substr(prefix.size());
    const std::size_t of = rest.find("-of-");
    const auto digits = [](const std::string& s) {
      return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
    };
    if (of != std::string::npos && digits(rest.substr(0, of)) && digits(rest.substr(of + 4)))
      found.push_back(out.has_parent_path() ? (dir / name).string() : name);
  }
  std::sort(found.begin(), found.end());
  return found;
}

std::uint64_t merge_shards(const std::string& output, const std::vector<std::string>& shards,
                           const std::function<bool()>& stop) {
  if (shards.empty())
    throw Error(Exit::no_input, "no shards of " + output + " to merge (expected " + output + ".shard-I-of-N files)");
  std::vector<ShardInfo> infos;
  for (const auto& path : shards) {
    if (same_path_key(path) == same_path_key(output))
      throw Error(Exit::usage, "the output " + output + " is one of the shards: it would be overwritten");
    infos.push_back(read_shard_info(path));
  }
  const ShardInfo& a = infos.front();
  for (const ShardInfo& b : infos) {
    if (b.key != a.key)
      throw Error(Exit::data, b.path + " is a shard of another run than " + a.path +
                                  " (its inputs or options differ): merge only the shards of one command");
    std::string differs;
    if (b.count != a.count) differs = "the shard count (" + std::to_string(b.count) + ", not " +
                                      std::to_string(a.count) + ")";
    else if (b.format != a.format) differs = "the format";
    else if (b.precision != a.precision) differs = "the precision";
    else if (b.n_vertices != a.n_vertices || b.dim != a.dim) differs = "the vertex count or dimension";
    else if (b.normals != a.normals) differs = "the normals";
    else if (b.fps != a.fps) differs = "the frame rate";
    else if (b.n_total != a.n_total || b.run_frames != a.run_frames) differs = "the run's frames";
    else if (b.faces != a.faces) differs = "the faces";
    if (!differs.empty())
      throw Error(Exit::data, b.path + " differs from " + a.path + " in " + differs + ": not shards of one run");
  }
  std::vector<const ShardInfo*> by_index(static_cast<std::size_t>(a.count) + 1, nullptr);
  for (const ShardInfo& b : infos) {
    const ShardInfo*& slot = by_index[static_cast<std::size_t>(b.index)];
    if (slot)
      throw Error(Exit::data, "shard " + std::to_string(b.index) + " of " + std::to_string(a.count) +
                                  " is given twice: " + slot->path + " and " + b.path);
    slot = &b;
    const ShardRange range = shard_range(static_cast<int>(a.run_frames.size()), b.index, b.count);
    if (range.first != b.first || range.n_frames != b.n_frames)
      throw Error(Exit::data, b.path + " holds frames " + std::to_string(b.first + 1) + " to " +
                                  std::to_string(b.first + b.n_frames) + " of the selection, expected " +
                                  std::to_string(range.first + 1) + " to " +
                                  std::to_string(range.first + range.n_frames));
  }
  std::string missing;
  int n_missing = 0;
  for (int k = 1; k <= a.count; ++k) {
    if (by_index[static_cast<std::size_t>(k)]) continue;
    if (n_missing++ < 4) missing += (missing.empty() ? "" : ", ") + shard_path(output, k, a.count);
  }
  if (n_missing)
    throw Error(Exit::no_input, std::to_string(n_missing) + " of " + std::to_string(a.count) + " shards missing: " +
                                    missing + (n_missing > 4 ? ", ..." : ""));

  std::error_code ec;
  if (std::filesystem::is_directory(output, ec))
    throw Error(Exit::usage, output + " is a folder: name the " + extension_of(a.format) + " file to write");
  const FrameFormat named = frame_format_from_path(output, a.format);
  if (named != a.format || detail::lower_extension(output) != extension_of(a.format))
    throw Error(Exit::usage, "the output " + output + " is not a ." + extension_of(a.format) +
                                 " file, and the shards hold a " + extension_of(a.format) + " run");

  OutputSpec spec;
  spec.format = a.format;
  spec.pattern = output;
  spec.frames = a.run_frames;
  spec.normals = a.normals;
  spec.fps = a.fps;
  spec.stop = stop;
  spec.resume_precision = a.precision;
  Shape topology;
  topology.V = Eigen::MatrixXd::Zero(a.n_vertices, a.dim);
  topology.F = a.faces;
  topology.source = a.path;
  FrameWriter writer(spec, topology, static_cast<int>(a.run_frames.size()));

  const bool f64 = a.precision == Precision::f64;
  const std::size_t value_bytes = f64 ? 8 : 4;
  const std::size_t positions = static_cast<std::size_t>(a.n_vertices) * static_cast<std::size_t>(a.dim);
  const std::size_t normals = a.normals ? static_cast<std::size_t>(a.n_vertices) * 3 : 0;
  const std::size_t frames_per_read =
      std::max<std::size_t>(1, (std::size_t(16) << 20) / static_cast<std::size_t>(a.frame_bytes));
  // The pieces to read, in the output's order: shard by shard, at most 16 MiB of frames each.
  struct Piece {
    const ShardInfo* shard;
    int done, n;
  };
  std::vector<Piece> pieces;
  for (int k = 1; k <= a.count; ++k) {
    const ShardInfo* s = by_index[static_cast<std::size_t>(k)];
    for (int done = 0; done < s->n_frames;) {
      const int n = static_cast<int>(std::min<std::size_t>(frames_per_read, static_cast<std::size_t>(s->n_frames - done)));
      pieces.push_back({s, done, n});
      done += n;
    }
  }
  // A piece's values as a block wants them: positions of every frame, then normals of every frame.
  struct Buffer {
    std::vector<unsigned char> raw, split_positions, split_normals;
    const unsigned char* positions = nullptr;
    const unsigned char* normals = nullptr;
  };
  const auto load = [&](const Piece& piece, Buffer& buffer) {
    const ShardInfo& s = *piece.shard;
    const File file = open_for_reading(s.path);
    const std::uint64_t at = s.data_offset + static_cast<std::uint64_t>(piece.done) * s.frame_bytes;
    if (fseeko(file.get(), static_cast<off_t>(at), SEEK_SET) != 0)
      throw Error(Exit::io, "cannot seek in " + s.path + ": " + std::strerror(errno));
    const std::size_t bytes = static_cast<std::size_t>(piece.n) * static_cast<std::size_t>(s.frame_bytes);
    buffer.raw.resize(bytes);
    read_exactly(file.get(), s.path, buffer.raw.data(), bytes, at,
                 "frame " + std::to_string(piece.done + 1) + " of its " + std::to_string(s.n_frames));
    if (!detail::host_is_little_endian())
      for (std::size_t v = 0; v < bytes; v += value_bytes)
        std::reverse(buffer.raw.begin() + v, buffer.raw.begin() + v + value_bytes);
    buffer.positions = buffer.raw.data();
    buffer.normals = nullptr;
    if (normals) {
      // Positions, then normals, per frame in the file; a block holds all positions, then all normals.
      buffer.split_positions.resize(static_cast<std::size_t>(piece.n) * positions * value_bytes);
      buffer.split_normals.resize(static_cast<std::size_t>(piece.n) * normals * value_bytes);
      for (int f = 0; f < piece.n; ++f) {
        const unsigned char* frame = buffer.raw.data() + static_cast<std::size_t>(f) * s.frame_bytes;
        std::memcpy(buffer.split_positions.data() + static_cast<std::size_t>(f) * positions * value_bytes, frame,
                    positions * value_bytes);
        std::memcpy(buffer.split_normals.data() + static_cast<std::size_t>(f) * normals * value_bytes,
                    frame + positions * value_bytes, normals * value_bytes);
      }
      buffer.positions = buffer.split_positions.data();
      buffer.normals = buffer.split_normals.data();
    }
  };
  // Double buffering: the next piece is read on a thread of its own while this one is written, so a merge takes
  // about as long as the slower of reading and writing, not their sum. The buffers outlive the pending read.
  Buffer buffers[2];
  std::future<void> next;
  std::uint64_t bytes_read = 0;
  if (!pieces.empty()) next = std::async(std::launch::async, load, std::cref(pieces[0]), std::ref(buffers[0]));
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    next.get();
    if (p + 1 < pieces.size())
      next = std::async(std::launch::async, load, std::cref(pieces[p + 1]), std::ref(buffers[(p + 1) % 2]));
    const Piece& piece = pieces[p];
    const Buffer& buffer = buffers[p % 2];
    FrameBlock block;
    block.first_frame = piece.shard->first + piece.done;
    block.n_frames = piece.n;
    block.n_vertices = a.n_vertices;
    block.dim = a.dim;
    if (f64) {
      block.f64 = reinterpret_cast<const double*>(buffer.positions);
      block.normals_f64 = reinterpret_cast<const double*>(buffer.normals);
    } else {
      block.f32 = reinterpret_cast<const float*>(buffer.positions);
      block.normals_f32 = reinterpret_cast<const float*>(buffer.normals);
    }
    writer.write(block);
    bytes_read += static_cast<std::uint64_t>(piece.n) * piece.shard->frame_bytes;
  }
  writer.finish();
  return bytes_read;
}

}  // namespace morphcl
