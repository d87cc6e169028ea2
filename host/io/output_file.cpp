// Temporary names, files that are only kept once complete, and the claim of one run on one output.
#include "io/output_file.hpp"

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "morphcl/error.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl::detail {

const std::string& run_token() {
  static const std::string token = [] {
    std::uint64_t mix = static_cast<std::uint64_t>(getpid()) * 0x9E3779B97F4A7C15ull;
    std::FILE* random = std::fopen("/dev/urandom", "rb");
    std::uint32_t bits = 0;
    if (random) {
      if (std::fread(&bits, sizeof bits, 1, random) != 1) bits = 0;
      std::fclose(random);
    }
    mix ^= static_cast<std::uint64_t>(std::time(nullptr)) ^ bits;
    char text[48];
    std::snprintf(text, sizeof text, "%ld-%08x", static_cast<long>(getpid()), static_cast<unsigned>(mix ^ (mix >> 32)));
    return std::string(text);
  }();
  return token;
}

std::string part_name(const std::string& final_path, const std::string& token) {
  return final_path + ".part-" + token;
}

void OutFile::create(const std::string& path) {
  discard();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) throw Error(Exit::cant_create, "cannot create " + path + ": " + std::strerror(errno));
  file_ = fdopen(fd, "wb");
  if (!file_) {
    const int saved_errno = errno;
    ::close(fd);
    std::remove(path.c_str());
    throw Error(Exit::cant_create, "cannot create " + path + ": " + std::strerror(saved_errno));
  }
  path_ = path;
}

void OutFile::write(const void* bytes, std::size_t n) {
  if (n == 0) return;
  errno = 0;
  if (std::fwrite(bytes, 1, n, file_) != n) fail_write();
}

void OutFile::write_at_start(const std::string& bytes) {
  errno = 0;
  if (fseeko(file_, 0, SEEK_SET) != 0) fail_write();
  write(bytes);
  if (fseeko(file_, 0, SEEK_END) != 0) fail_write();
}

void OutFile::close() {
  if (!file_) return;
  errno = 0;
  const bool failed = std::ferror(file_) != 0;
  const int status = std::fclose(file_);
  file_ = nullptr;
  if (failed || status != 0) fail_write();
}

void OutFile::commit(const std::string& final_path) {
  close();
  if (std::rename(path_.c_str(), final_path.c_str()) != 0) {
    const int saved_errno = errno;
    const std::string from = path_;
    discard();
    throw Error(Exit::cant_create,
                "cannot rename " + from + " to " + final_path + ": " + std::strerror(saved_errno));
  }
  path_.clear();
}

void OutFile::open_existing(const std::string& path, bool keep_some, std::uint64_t keep) {
  discard();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | (keep_some ? 0 : O_TRUNC), 0666);
  if (fd < 0) throw Error(Exit::cant_create, "cannot create " + path + ": " + std::strerror(errno));
  if ((keep_some && ftruncate(fd, static_cast<off_t>(keep)) != 0) ||
      lseek(fd, 0, SEEK_END) < 0 || !(file_ = fdopen(fd, "wb"))) {
    const int saved_errno = errno;
    ::close(fd);
    throw Error(Exit::cant_create, "cannot open " + path + " to continue it: " + std::strerror(saved_errno));
  }
  path_ = path;
}

void OutFile::keep() noexcept {
  if (file_) std::fclose(file_);
  file_ = nullptr;
  path_.clear();
}

std::string OutFile::release_name() {
  close();
  std::string name = path_;
  path_.clear();
  return name;
}

void OutFile::discard() noexcept {
  if (file_) std::fclose(file_);
  file_ = nullptr;
  if (!path_.empty()) std::remove(path_.c_str());
  path_.clear();
}

void OutFile::fail_write() {
  const std::string why = errno ? std::strerror(errno) : "write error";
  throw Error(Exit::io, "cannot write " + path_ + ": " + why);
}

std::string OutputClaim::take(const std::string& output) {
  const std::filesystem::path target(output);
  const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  path_ = (dir / ("." + target.filename().string() + ".lock")).string();
  for (int attempt = 0; attempt < 100; ++attempt) {
    fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd_ < 0) {
      const int saved_errno = errno;
      path_.clear();
      throw Error(Exit::cant_create, "cannot create the lock file " + (dir / ("." + target.filename().string() +
                                     ".lock")).string() + " for " + output + ": " + std::strerror(saved_errno));
    }
    if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int saved_errno = errno;
      const std::string holder = read_all();
      ::close(fd_);
      fd_ = -1;
      const std::string lock = path_;
      path_.clear();
      if (saved_errno == EWOULDBLOCK) {
        const std::string pid = holder.substr(0, holder.find('-'));
        throw Error(Exit::cant_create, output + " is being written by another morphcl run (pid " +
                                           (pid.empty() ? std::string("unknown") : pid) + ", lock file " + lock +
                                           "): wait for it to end, or write elsewhere");
      }
      throw Error(Exit::cant_create, "cannot lock " + lock + ": " + std::strerror(saved_errno));
    }
    // The previous holder may have removed the file between our open and our lock: then lock the new one.
    struct stat held {}, named {};
    if (fstat(fd_, &held) == 0 && stat(path_.c_str(), &named) == 0 && held.st_ino == named.st_ino &&
        held.st_dev == named.st_dev) {
      const std::string stale = read_all();
      const std::string mine = run_token() + "\n";
      if (ftruncate(fd_, 0) != 0 || pwrite(fd_, mine.data(), mine.size(), 0) != static_cast<ssize_t>(mine.size())) {
        const int saved_errno = errno;
        release();
        throw Error(Exit::cant_create, "cannot write the lock file for " + output + ": " + std::strerror(saved_errno));
      }
      return stale.substr(0, stale.find('\n'));
    }
    ::close(fd_);
    fd_ = -1;
  }
  throw Error(Exit::cant_create, "cannot take the lock file " + path_ + " for " + output);
}

void OutputClaim::release() noexcept {
  if (fd_ < 0) return;
  ::unlink(path_.c_str());
  ::close(fd_);
  fd_ = -1;
  path_.clear();
}

std::string OutputClaim::read_all() const {
  std::string text;
  char buffer[256];
  ssize_t got = 0;
  off_t at = 0;
  while ((got = pread(fd_, buffer, sizeof buffer, at)) > 0 && text.size() < 4096) {
    text.append(buffer, static_cast<std::size_t>(got));
    at += got;
  }
  return text;
}

}  // namespace morphcl::detail

namespace morphcl {

std::string create_temporary(const std::string& final_path) {
  const std::string part = detail::part_name(final_path, detail::run_token());
  detail::OutFile file;
  file.create(part);
  file.close();
  return file.release_name();
}

}  // namespace morphcl
