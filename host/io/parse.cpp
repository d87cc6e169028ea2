// What the readers share: reading a file whole, errors with the file and the line or byte, tokens, numbers, and the
// shapes made of what was parsed.
#include "io/parse.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <system_error>

#include "morphcl/error.hpp"

namespace morphcl::detail {

std::string read_file(const std::string& path) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) throw Error(Exit::no_input, "cannot open " + path + ": " + std::strerror(errno));
  std::string data;
  char buffer[1 << 16];
  for (;;) {
    const std::size_t n = std::fread(buffer, 1, sizeof buffer, file);
    data.append(buffer, n);
    if (n < sizeof buffer) break;
  }
  const bool failed = std::ferror(file) != 0;
  const int saved_errno = errno;
  std::fclose(file);
  if (failed) throw Error(Exit::no_input, "cannot read " + path + ": " + std::strerror(saved_errno));
  return data;
}

[[noreturn]] void fail_at(const std::string& path, long line, const std::string& what) {
  throw Error(Exit::data, at_line(path, line, what));
}

[[noreturn]] void fail_in(const std::string& path, const std::string& what) {
  throw Error(Exit::data, path + ": " + what);
}

[[noreturn]] void fail_at_byte(const std::string& path, std::size_t byte, const std::string& what) {
  throw Error(Exit::data, path + ": byte " + std::to_string(byte) + ": " + what);
}

/// A token as it appears in messages: quoted, cut short, with unprintable bytes escaped.
std::string quote_token(std::string_view token) {
  constexpr std::size_t limit = 40;
  std::string out = "'";
  for (std::size_t i = 0; i < token.size() && i < limit; ++i) {
    const auto c = static_cast<unsigned char>(token[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", static_cast<unsigned>(c));
      out += hex;
    }
  }
  if (token.size() > limit) out += "...";
  return out + "'";
}

bool is_blank(std::string_view text) { return text.find_first_not_of(" \t\r\n") == std::string_view::npos; }

void split(std::string_view line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
}

std::string_view strip_comment(std::string_view line) { return line.substr(0, line.find('#')); }

/// The next line with content (comments removed) as tokens; false at the end of the text.
bool next_tokens(LineCursor& lines, std::vector<std::string_view>& tokens) {
  std::string_view line;
  while (lines.next(line)) {
    split(strip_comment(line), tokens);
    if (!tokens.empty()) return true;
  }
  tokens.clear();
  return false;
}

/// A decimal number, the whole token, independent of the C locale; a leading '+' is allowed.
Parsed parse_double(std::string_view token, double& value) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-' && token[1] != '+') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  const auto result = std::from_chars(token.data(), end, value);
  if (result.ec == std::errc::result_out_of_range && result.ptr == end) return Parsed::out_of_range;
  if (result.ec != std::errc() || result.ptr != end) return Parsed::malformed;
  if (!std::isfinite(value)) return Parsed::not_finite;
  return Parsed::ok;
}

std::string number_problem(Parsed parsed, std::string_view token, const std::string& what) {
  switch (parsed) {
    case Parsed::not_finite: return "expected a finite number for " + what + ", found " + quote_token(token);
    case Parsed::out_of_range:
      return "expected a finite number for " + what + ", found " + quote_token(token) + " (out of range)";
    default: return "expected a number for " + what + ", found " + quote_token(token);
  }
}

double number_at(const std::string& path, long line, std::string_view token, const std::string& what) {
  double value = 0.0;
  const Parsed parsed = parse_double(token, value);
  if (parsed != Parsed::ok) fail_at(path, line, number_problem(parsed, token, what));
  return value;
}

bool parse_integer(std::string_view token, long long& value) {
  const char* end = token.data() + token.size();
  const auto result = std::from_chars(token.data(), end, value);
  return result.ec == std::errc() && result.ptr == end;
}

long long integer_at(const std::string& path, long line, std::string_view token, const std::string& what,
                     long long lowest, long long highest) {
  long long value = 0;
  if (!parse_integer(token, value))
    fail_at(path, line, "expected an integer for " + what + ", found " + quote_token(token));
  if (value < lowest || value > highest) {
    fail_at(path, line,
            what + " " + quote_token(token) + " is out of range " + std::to_string(lowest) + ".." +
                std::to_string(highest));
  }
  return value;
}

void append_fan(std::vector<int>& triangles, const int* corners, std::size_t n) {
  for (std::size_t k = 1; k + 1 < n; ++k) {
    triangles.push_back(corners[0]);
    triangles.push_back(corners[k]);
    triangles.push_back(corners[k + 1]);
  }
}

Shape make_shape(const std::string& path, const std::vector<double>& coords, int dim,
                 const std::vector<int>& triangles) {
  Shape shape;
  const auto n_vertices = static_cast<Eigen::Index>(coords.size() / dim);
  shape.V.resize(n_vertices, dim);
  for (Eigen::Index i = 0; i < n_vertices; ++i) {
    for (int c = 0; c < dim; ++c) shape.V(i, c) = coords[static_cast<std::size_t>(i) * dim + c];
  }
  const auto n_triangles = static_cast<Eigen::Index>(triangles.size() / 3);
  shape.F.resize(n_triangles, 3);
  for (Eigen::Index t = 0; t < n_triangles; ++t) {
    for (int c = 0; c < 3; ++c) shape.F(t, c) = triangles[static_cast<std::size_t>(t) * 3 + c];
  }
  shape.source = path;
  return shape;
}

Shape make_tet_shape(const std::string& path, const std::vector<double>& coords, const std::vector<int>& corners) {
  Shape shape = make_shape(path, coords, 3, {});
  const auto n_tets = static_cast<Eigen::Index>(corners.size() / 4);
  shape.T.resize(n_tets, 4);
  for (Eigen::Index t = 0; t < n_tets; ++t) {
    for (int c = 0; c < 4; ++c) shape.T(t, c) = corners[static_cast<std::size_t>(t) * 4 + c];
  }
  return shape;
}

[[noreturn]] void fail_no_vertices(const std::string& path, const std::string& text, const std::string& hint) {
  if (is_blank(text)) fail_in(path, "the file is empty");
  fail_in(path, "no vertices (" + hint + ")");
}

[[noreturn]] void fail_no_faces(const std::string& path, const std::string& hint) {
  fail_in(path, "no faces: a mesh needs at least one face (" + hint + "); a 2-D polygon belongs in a .txt or .xy file");
}

}  // namespace morphcl::detail
