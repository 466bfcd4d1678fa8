#pragma once
// Shared by the harnesses: the loaders take a path, so each input is written to a file in a
// per-process folder (in /dev/shm when there is one: no disk traffic), reused for every input
// and removed at exit (a crash leaves it behind: libFuzzer then ends with _Exit).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace grainfit::fuzz {

inline const std::filesystem::path& work_dir() {
  // On the heap and never freed: a static path would be destroyed before the atexit handler that
  // removes the folder runs (handlers run in reverse order of registration).
  static const std::filesystem::path* dir = [] {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path root = fs::is_directory("/dev/shm", ec) ? fs::path("/dev/shm") : fs::temp_directory_path();
    auto* d = new fs::path(root / ("grainfit-fuzz-" + std::to_string(::getpid())));
    fs::create_directories(*d);
    std::atexit([] {
      std::error_code e;
      fs::remove_all(work_dir(), e);
    });
    return d;
  }();
  return *dir;
}

/// Writes `bytes` to work_dir()/name (replacing it) and returns the path.
inline std::string write_file(const std::string& name, std::string_view bytes) {
  const std::filesystem::path p = work_dir() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) std::abort();  // a harness that cannot write its input would fuzz nothing
  return p.string();
}

/// Copies a file of the source tree into work_dir() under its own name.
inline void copy_from_source(const std::string& relative) {
  namespace fs = std::filesystem;
  const fs::path from = fs::path(GRAINFIT_SOURCE_DIR) / relative;
  fs::copy_file(from, work_dir() / from.filename(), fs::copy_options::overwrite_existing);
}

/// With GRAINFIT_FUZZ_VERBOSE set (e.g. when replaying a corpus: ./fuzz_scene corpus/scene/*),
/// prints what the loader said, to check that seeds get through and messages read well.
inline void explain(const char* what, const std::string& message) {
  static const bool verbose = std::getenv("GRAINFIT_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "[%s] %s\n", what, message.empty() ? "ok" : message.c_str());
}

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace grainfit::fuzz
