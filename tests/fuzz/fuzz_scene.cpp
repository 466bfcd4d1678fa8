// Fuzzes load_scene: the bytes are written to a scene file (the loader reads a path and resolves
// relative paths against its folder) and parsed, validated and size-checked as `dem` would.
#include <cstdlib>

#include "fuzz_util.hpp"
#include "grainfit/scene/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = grainfit::fuzz::write_file("scene.json", grainfit::fuzz::as_text(data, size));
  auto scene = grainfit::load_scene(path);
  grainfit::fuzz::explain("load_scene", scene.status().message());
  if (!scene.ok()) {
    if (scene.status().message().empty()) std::abort();  // every error must say what is wrong
    return 0;
  }
  // An accepted scene must be one the simulation accepts.
  const grainfit::Scene& s = scene.value();
  if (!s.sample.validate().ok() || !s.model.validate().ok() || !s.numerics.validate().ok() ||
      !s.preparation.validate().ok() || (s.path && !s.path->validate().ok()))
    std::abort();
  return 0;
}
