#pragma once
// The files a FrameWriter writes (private to the library): temporary names unique to the run, a file that is removed
// unless it is committed under its final name, and the claim of one run on one output.
#include <cstdint>
#include <cstdio>
#include <string>

namespace morphcl::detail {

/// This process's mark on its temporary files and its claims: the pid and a random number, so that a name is
/// unique to the run even when a pid is reused.
const std::string& run_token();

/// The temporary name of `final_path` for the run with `token`.
std::string part_name(const std::string& final_path, const std::string& token);

/// A file being written; removed again unless it was committed under its final name.
class OutFile {
 public:
  OutFile() = default;
  OutFile(const OutFile&) = delete;
  OutFile& operator=(const OutFile&) = delete;
  ~OutFile() { discard(); }

  /// Creates `path`, which must not exist yet (O_EXCL): a temporary name is never shared with another run.
  void create(const std::string& path);
  bool is_open() const { return file_ != nullptr; }
  const std::string& path() const { return path_; }

  void write(const std::string& bytes) { write(bytes.data(), bytes.size()); }
  void write(const void* bytes, std::size_t n);
  /// Writes `bytes` over the file's first bytes (a header known only at the end), then goes on at its end.
  void write_at_start(const std::string& bytes);

  void close();

  /// Closes the file and renames it to `final_path`; from then on it is no longer ours to remove.
  void commit(const std::string& final_path);

  /// Opens `path` to write over it: from scratch (truncated), or keeping its first `keep` bytes and appending.
  void open_existing(const std::string& path, bool keep_some, std::uint64_t keep);

  /// Closes the file, errors ignored, and leaves it where it is (a resumable file kept after an interruption).
  void keep() noexcept;

  /// Stops owning the (closed) file: it stays under its temporary name.
  std::string release_name();

  void discard() noexcept;

 private:
  [[noreturn]] void fail_write();

  std::FILE* file_ = nullptr;
  std::string path_;
};

/// The claim of one run on one output: a lock file beside it, `<dir>/.<name>.lock`, held with flock(2) for as
/// long as the run writes. The kernel drops the lock when the process ends however it ends (kill -9 too), so a
/// claim file whose lock can be taken was left by a run that no longer runs: stale. The file records the holder's
/// token (pid-random) so that its successor can remove the temporaries it left.
class OutputClaim {
 public:
  OutputClaim() = default;
  OutputClaim(const OutputClaim&) = delete;
  OutputClaim& operator=(const OutputClaim&) = delete;
  ~OutputClaim() { release(); }

  /// Takes the claim on `output` (a single file's path or a sequence's pattern) or throws Error(cant_create)
  /// naming the run that holds it. Returns the token of a stale claim it took over ("" if there was none).
  std::string take(const std::string& output);

  /// Removes the lock file (still holding the lock, so no other run can have taken it) and drops the lock.
  void release() noexcept;

 private:
  std::string read_all() const;

  int fd_ = -1;
  std::string path_;
};

}  // namespace morphcl::detail
