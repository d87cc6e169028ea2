#pragma once
// Errors that reach the user: each carries the sysexits.h code the command line exits with.
#include <stdexcept>
#include <string>

namespace morphcl {

/// Exit codes after sysexits.h.
enum class Exit : int {
  ok = 0,
  usage = 64,        // EX_USAGE: bad command line
  data = 65,         // EX_DATAERR: malformed input, shapes that do not correspond
  no_input = 66,     // EX_NOINPUT: an input file is missing or unreadable
  unavailable = 69,  // EX_UNAVAILABLE: no usable OpenCL platform, device or precision
  software = 70,     // EX_SOFTWARE: internal error, or a failed --check
  cant_create = 73,  // EX_CANTCREAT: an output cannot be created
  io = 74,           // EX_IOERR: an output could not be written completely
};

class Error : public std::runtime_error {
 public:
  Error(Exit code, const std::string& message) : std::runtime_error(message), code_(code) {}
  Exit code() const { return code_; }
  int exit_code() const { return static_cast<int>(code_); }

 private:
  Exit code_;
};

/// "file:line: message", the form every input error takes.
inline std::string at_line(const std::string& file, long line, const std::string& message) {
  return file + ":" + std::to_string(line) + ": " + message;
}

}  // namespace morphcl
