#pragma once
// Helpers that the readers and writers (io_read.cpp, io_write.cpp, io_anim.cpp) share; not part of the installed interface.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string>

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

}  // namespace morphcl::detail
