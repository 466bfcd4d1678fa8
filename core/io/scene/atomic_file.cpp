#include "grainfit/scene/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <fstream>

namespace grainfit {

namespace fs = std::filesystem;

std::string temporary_name(const fs::path& path) {
  static std::atomic<unsigned long> counter{0};
  return path.string() + "." + std::to_string(::getpid()) + "." + std::to_string(counter++) + ".tmp";
}

TemporaryFile::~TemporaryFile() {
  if (kept) return;
  std::error_code ec;
  fs::remove(path, ec);
}

Status publish(TemporaryFile& tmp, const fs::path& path) {
  std::error_code ec;
  fs::rename(tmp.path, path, ec);
  if (ec) return Status::Error(ErrorCode::kIo, "cannot rename " + tmp.path + " to " + path.string() + ": " + ec.message());
  tmp.kept = true;
  return Status::Ok();
}

Status write_file_atomically(const fs::path& path, std::string_view contents) {
  TemporaryFile tmp{temporary_name(path)};
  {
    std::ofstream f(tmp.path, std::ios::binary);
    f.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    f.close();
    if (!f) return Status::Error(ErrorCode::kIo, "cannot write " + tmp.path);
  }
  return publish(tmp, path);
}

}  // namespace grainfit
