#pragma once
// What `dem run` writes: history.h5 (histories, metadata, packings), curves.csv, curves.png.
#include "grainfit/scene/run_scene.hpp"

namespace grainfit {

/// Writes every output of `run` into scene.output_dir (each file through a temporary and a
/// rename). `run` must have succeeded.
Status write_outputs(const Scene& scene, const SceneRun& run);

}  // namespace grainfit
