#pragma once
// PC2 and MDD (private to the library): both are a header of 4-byte words and frames of float32 x y z per vertex,
// little-endian in PC2 and big-endian in MDD. Layouts are described in README ("Outputs").
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <string>
#include <vector>

#include "io/encode.hpp"
#include "io/parse.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/io/io.hpp"

namespace morphcl::detail {

/// PC2: char[12] "POINTCACHE2\0", int32 version 1, int32 points, float start_frame, float sample_rate,
/// int32 samples, all little-endian; the frames follow (frame k at byte 32 + 12 * points * k).
constexpr std::size_t kPc2HeaderBytes = 32;
std::string pc2_header(int n_vertices, int n_frames, double start_frame, double sample_rate);

/// MDD: big-endian int32 frames, int32 points, float times[frames] (seconds); the frames follow as big-endian
/// float32 x y z per vertex.
std::string mdd_header(int n_vertices, const std::vector<double>& times);

/// Appends the 4 bytes of `value` (a float or int32) in the requested byte order.
template <typename T>
void append_word(std::string& out, T value, bool big_endian) {
  static_assert(sizeof(T) == 4, "PC2 and MDD words are 4 bytes");
  char bytes[4];
  std::memcpy(bytes, &value, 4);
  if (big_endian == host_is_little_endian()) std::reverse(bytes, bytes + 4);
  out.append(bytes, 4);
}

/// Frame f of the block as float32 x y z per vertex (z = 0 for 2-D frames), in the requested byte order. Float
/// 3-D frames in the host's order are copied whole; the rest goes value by value.
void append_xyz(std::string& out, const FrameBlock& block, int f, bool big_endian);

/// Reads 4-byte words of one byte order, failing with the offset and what was expected when the file ends.
class WordReader {
 public:
  WordReader(const std::string& path, const std::string& data, bool big_endian)
      : path_(path), data_(data), big_endian_(big_endian) {}

  std::size_t position() const { return at_; }
  std::size_t left() const { return data_.size() - at_; }

  template <typename T>
  T word(const std::string& what) {
    if (left() < 4)
      fail_at_byte(path_, at_, "expected " + what + " (4 bytes), but the file ends after " + std::to_string(left()));
    char bytes[4];
    std::memcpy(bytes, data_.data() + at_, 4);
    if (big_endian_ == host_is_little_endian()) std::reverse(bytes, bytes + 4);
    T value;
    std::memcpy(&value, bytes, 4);
    at_ += 4;
    return value;
  }

  float finite_float(const std::string& what) {
    const std::size_t at = at_;
    const float value = word<float>(what);
    if (!std::isfinite(value)) fail_at_byte(path_, at, what + " is not a finite number");
    return value;
  }

 private:
  const std::string& path_;
  const std::string& data_;
  bool big_endian_;
  std::size_t at_ = 0;
};

/// Reads n_frames frames of n_vertices float32 x y z, naming the frame and vertex where the data ends.
void read_xyz_frames(WordReader& words, FrameData& out, const std::string& path);

/// An int32 count of at least `lowest`, else Error(data) at its offset.
int count_word(WordReader& words, const std::string& path, const std::string& what, int lowest);

}  // namespace morphcl::detail
