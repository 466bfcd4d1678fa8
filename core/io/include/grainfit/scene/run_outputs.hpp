#pragma once
// What `dem run` writes: history.h5 (histories, metadata, packings), curves.csv, curves.png.
#include "grainfit/scene/run_scene.hpp"

namespace grainfit {

/// Writes every output of `run` into scene.output_dir (each file through a temporary and a
/// rename). `run` must have succeeded.
Status write_outputs(const Scene& scene, const SceneRun& run);

/// history.h5's /history table of a path: one column per HistoryRow field, in output units
/// (strains in %, stresses in kPa) and signs; curves.csv's columns are five of them.
Table history_table(const std::vector<HistoryRow>& history);
/// history.h5's /preparation table: one row per equilibrium check of the preparation.
Table preparation_table(const PreparationResult& preparation);

}  // namespace grainfit
