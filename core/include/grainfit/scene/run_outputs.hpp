#pragma once
// What `dem run` writes: history.h5 (histories, metadata, packings), curves.csv, curves.png.
#include <string>

#include "grainfit/hdf5/hdf5_io.hpp"
#include "grainfit/paths.hpp"
#include "grainfit/preparation.hpp"
#include "grainfit/scene/scene.hpp"

namespace grainfit {

struct RunRecord {
  const Scene* scene = nullptr;
  PreparationResult preparation;  // empty when the packing was loaded
  bool prepared = false;
  Packing prepared_packing;
  std::optional<PathResult> path;
  Packing final_packing;
  double wall_time_s = 0;
};

Packing packing_of(const Simulation& sim);
/// Writes every output into scene.output_dir (each file through a temporary and a rename).
Status write_outputs(const RunRecord& run);

}  // namespace grainfit
