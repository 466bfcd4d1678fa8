#pragma once
// Writing a file so that no reader ever sees it half written: the contents go to a temporary
// beside it, then one rename publishes them. A failed write or rename removes the temporary and
// returns an error naming the file; the old file, if any, is left as it was.
#include <filesystem>
#include <string>
#include <string_view>

#include "grainfit/status.hpp"

namespace grainfit {

/// `path` + ".<pid>.<n>.tmp", n a per-process counter: two processes, or two threads of one,
/// writing the same file never share a temporary.
std::string temporary_name(const std::filesystem::path& path);

/// Removes a temporary file at the end of its scope unless `kept` (renamed into place).
struct TemporaryFile {
  std::string path;
  bool kept = false;
  TemporaryFile(std::string p) : path(std::move(p)) {}
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;
  ~TemporaryFile();
};

/// Renames a finished temporary into place (kept on success); the error names both files.
Status publish(TemporaryFile& tmp, const std::filesystem::path& path);

/// Writes `contents` to `path` atomically (binary: bytes as given).
Status write_file_atomically(const std::filesystem::path& path, std::string_view contents);

}  // namespace grainfit
