#pragma once
// How the writers put numbers into files (private to the library): text that reads back as the value written, and
// little-endian bytes whatever the host's byte order.
#include <charconv>
#include <cstdint>
#include <cstring>
#include <string>
#include <utility>

#include "morphcl/frames.hpp"

namespace morphcl::detail {

inline bool host_is_little_endian() {
  const std::uint16_t probe = 1;
  unsigned char first = 0;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

/// Appends `n` values as little-endian bytes, whatever the host's byte order.
template <typename T>
void append_little_endian(std::string& out, const T* values, std::size_t n) {
  const std::size_t start = out.size();
  out.resize(start + n * sizeof(T));
  char* dst = &out[start];
  std::memcpy(dst, values, n * sizeof(T));
  if (host_is_little_endian()) return;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t a = 0, b = sizeof(T) - 1; a < b; ++a, --b)
      std::swap(dst[i * sizeof(T) + a], dst[i * sizeof(T) + b]);
  }
}

/// The value as %.9g (float) or %.17g (double) would write it, independent of the C locale.
inline void append_number(std::string& out, double value, Precision precision) {
  char buffer[40];
  const auto result =
      precision == Precision::f32
          ? std::to_chars(buffer, buffer + sizeof buffer, static_cast<float>(value), std::chars_format::general, 9)
          : std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, 17);
  out.append(buffer, result.ptr);
}

/// The shortest text that reads back as exactly `value`.
inline void append_shortest(std::string& out, double value) {
  char buffer[40];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

}  // namespace morphcl::detail
