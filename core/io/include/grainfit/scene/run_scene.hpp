#pragma once
// One scene run, as `dem run` makes it: the sample prepared (or a saved packing loaded), then the
// loading path. Shared by the `dem` command and the Python module, so that the two cannot
// diverge; what is printed and written stays with the caller.
#include <functional>
#include <optional>
#include <string>

#include "grainfit/hdf5/hdf5_io.hpp"
#include "grainfit/paths.hpp"
#include "grainfit/preparation.hpp"
#include "grainfit/scene/scene.hpp"

namespace grainfit {

/// Where a scene run stopped.
enum class SceneStage {
  kSetup,        ///< before any step: the packing, the cloud or the engine was refused (bad input)
  kPreparation,  ///< compaction or release failed (or a callback stopped it)
  kPath,         ///< the loading path failed (or a callback stopped it)
  kDone,         ///< everything ran
};

/// What a run produced. On failure the parts that finished are kept (a preparation before a
/// failed path, say).
struct SceneRun {
  /// Ok, or why the run stopped, with the message `dem` prints: "<scene file>: ..." for bad
  /// input, "preparation failed: ..." or "loading path failed: ..." for a failed simulation.
  Status status;
  SceneStage stage = SceneStage::kSetup;
  PreparationResult preparation;  ///< empty when the packing was loaded
  bool prepared = false;
  Packing prepared_packing;       ///< the sample after preparation (when prepared)
  std::optional<PathResult> path; ///< when the scene has a path and it finished
  Packing final_packing;          ///< the last state (when the setup succeeded)
  double wall_time_s = 0;
  /// Steps run, and how many of them ran on the OpenMP team (a thread request is honoured only
  /// where threads pay: SimulationOptions::min_rows_for_threads and adaptive_threads).
  std::uint64_t steps = 0, threaded_steps = 0;

  bool ok() const { return status.ok(); }
  /// Bad input (`dem` exits 2) rather than a failed simulation (exit 1).
  bool bad_input() const { return !status.ok() && stage == SceneStage::kSetup; }
};

/// Hooks into a run. Each progress callback returns false to stop the run at that record (the
/// run then fails with ErrorCode::kNotConverged, "... aborted by the caller").
struct SceneRunCallbacks {
  PreparationProgress preparation;  ///< at every equilibrium check of the preparation
  /// Once the preparation has finished, before the path starts.
  std::function<void(const PreparationResult&)> prepared;
  PathProgress path;                ///< at every history record of the path
};

/// The state of a simulation as a packing (particles, cell, contacts, model, time and step).
Packing packing_of(const Simulation& sim);

/// Runs `scene`; `scene_file` names it in messages about bad input. Never throws or aborts.
SceneRun run_scene(const Scene& scene, const std::string& scene_file, const SceneRunCallbacks& callbacks = {});

}  // namespace grainfit
