#pragma once
// What the readers share (private to the library): the whole file as bytes, errors that name the file and the line
// or byte, lines and tokens split the way tinyobjloader splits them, locale-independent numbers, and shapes made of
// what was parsed.
#include <algorithm>
#include <cctype>
#include <cstddef>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "morphcl/shape.hpp"

namespace morphcl::detail {

/// The extension of the path's file name in lowercase, without the dot; "" when it has none.
inline std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

/// The whole file as bytes; Error(no_input) naming the path when it cannot be opened or read.
std::string read_file(const std::string& path);

/// Error(data) as "path:line: what", "path: what" and "path: byte N: what".
[[noreturn]] void fail_at(const std::string& path, long line, const std::string& what);
[[noreturn]] void fail_in(const std::string& path, const std::string& what);
[[noreturn]] void fail_at_byte(const std::string& path, std::size_t byte, const std::string& what);

/// A token as it appears in messages: quoted, cut short, with unprintable bytes escaped.
std::string quote_token(std::string_view token);

bool is_blank(std::string_view text);

/// Lines split at "\n", "\r\n" or a lone "\r", the way tinyobjloader splits them, so line numbers agree.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text, long first_line = 1) : text_(text), number_(first_line - 1) {}

  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    std::size_t end = pos_;
    while (end < text_.size() && text_[end] != '\n' && text_[end] != '\r') ++end;
    line = text_.substr(pos_, end - pos_);
    if (end < text_.size()) end += (text_[end] == '\r' && end + 1 < text_.size() && text_[end + 1] == '\n') ? 2 : 1;
    pos_ = end;
    ++number_;
    return true;
  }
  long number() const { return number_; }
  std::size_t offset() const { return pos_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  long number_;
};

/// The line's tokens, separated by spaces and tabs.
void split(std::string_view line, std::vector<std::string_view>& tokens);

std::string_view strip_comment(std::string_view line);

/// The next line with content (comments removed) as tokens; false at the end of the text.
bool next_tokens(LineCursor& lines, std::vector<std::string_view>& tokens);

enum class Parsed { ok, malformed, not_finite, out_of_range };

/// A decimal number, the whole token, independent of the C locale; a leading '+' is allowed.
Parsed parse_double(std::string_view token, double& value);

std::string number_problem(Parsed parsed, std::string_view token, const std::string& what);

/// The token as a finite number, or Error(data) at the line naming `what`.
double number_at(const std::string& path, long line, std::string_view token, const std::string& what);

bool parse_integer(std::string_view token, long long& value);

/// The token as an integer in [lowest, highest], or Error(data) at the line naming `what`.
long long integer_at(const std::string& path, long line, std::string_view token, const std::string& what,
                     long long lowest, long long highest);

constexpr long long max_count = std::numeric_limits<int>::max();

/// The triangles of a face of n corners as a fan (corner 0, k, k+1).
void append_fan(std::vector<int>& triangles, const int* corners, std::size_t n);

Shape make_shape(const std::string& path, const std::vector<double>& coords, int dim,
                 const std::vector<int>& triangles);

/// A tetrahedral mesh (Shape::T) of coords (3 per vertex) and corners (4 per tetrahedron, 0-based, already checked
/// by the reader: in range, no vertex twice).
Shape make_tet_shape(const std::string& path, const std::vector<double>& coords, const std::vector<int>& corners);

/// The vertex that the tetrahedron's four corners name twice, or -1 when they are four different vertices.
inline int repeated_corner(const int* corners) {
  for (int a = 0; a < 4; ++a)
    for (int b = a + 1; b < 4; ++b)
      if (corners[a] == corners[b]) return corners[a];
  return -1;
}

[[noreturn]] void fail_no_vertices(const std::string& path, const std::string& text, const std::string& hint);
[[noreturn]] void fail_no_faces(const std::string& path, const std::string& hint);

}  // namespace morphcl::detail
