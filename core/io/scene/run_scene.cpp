#include "grainfit/scene/run_scene.hpp"

#include <chrono>

namespace grainfit {

Packing packing_of(const Simulation& sim) {
  Packing p;
  p.particles = sim.particles();
  p.cell = sim.cell();
  p.contacts = sim.pairs();
  p.model = sim.model();
  p.number_attributes["time_s"] = sim.time();
  p.number_attributes["steps"] = static_cast<double>(sim.step_count());
  return p;
}

namespace {

/// The engine, from the saved packing or from a new cloud; errors are bad input, named as `dem`
/// has always named them.
Result<Simulation> create_simulation(const Scene& scene, const std::string& file) {
  if (scene.packing_file) {
    auto packing = load_packing(*scene.packing_file, "/packing");
    if (!packing.ok())
      // Name the scene and its key too: the packing file is only the value of 'packing_file'.
      return Status::Invalid(file + ": key 'packing_file' = \"" + *scene.packing_file +
                             "\" could not be loaded: " + packing.status().message());
    Packing& p = packing.value();
    if (scene.packing_n_particles && *scene.packing_n_particles != p.particles.size())
      return Status::Invalid(file + ": key 'sample.n_particles' = " + std::to_string(*scene.packing_n_particles) +
                             " but 'packing_file' \"" + *scene.packing_file + "\" holds " +
                             std::to_string(p.particles.size()) +
                             " spheres; remove sample.n_particles to use the packing as it is, or give a packing of that size");
    auto sim = Simulation::create(p.particles, p.cell, scene.model, scene.numerics, p.contacts);
    if (!sim.ok()) return Status::Invalid(file + ": " + sim.status().message());
    return sim;
  }
  auto cloud = make_cloud(scene.sample);
  if (!cloud.ok()) return Status::Invalid(file + ": " + cloud.status().message());
  auto sim = Simulation::create(cloud.value().particles, cloud.value().cell, scene.model, scene.numerics);
  if (!sim.ok()) return Status::Invalid(file + ": " + sim.status().message());
  return sim;
}

}  // namespace

SceneRun run_scene(const Scene& scene, const std::string& scene_file, const SceneRunCallbacks& callbacks) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  SceneRun run;
  auto sim_or = create_simulation(scene, scene_file);
  if (!sim_or.ok()) {
    run.status = sim_or.status();
    return run;
  }
  Simulation sim = std::move(sim_or).value();

  if (!scene.packing_file) {
    run.stage = SceneStage::kPreparation;
    auto prep = prepare_sample(sim, scene.preparation, callbacks.preparation);
    if (!prep.ok()) {
      run.status = Status::Error(prep.status().code(), "preparation failed: " + prep.status().message());
      run.final_packing = packing_of(sim);
      run.wall_time_s = elapsed();
      run.steps = sim.step_count(), run.threaded_steps = sim.threaded_steps();
      return run;
    }
    run.preparation = std::move(prep).value();
    run.prepared = true;
    run.prepared_packing = packing_of(sim);
    if (callbacks.prepared) callbacks.prepared(run.preparation);
  }

  if (scene.path) {
    run.stage = SceneStage::kPath;
    auto path = run_path(sim, *scene.path, scene.residual_from_eps, callbacks.path);
    if (!path.ok()) {
      run.status = Status::Error(path.status().code(), "loading path failed: " + path.status().message());
      run.final_packing = packing_of(sim);
      run.wall_time_s = elapsed();
      run.steps = sim.step_count(), run.threaded_steps = sim.threaded_steps();
      return run;
    }
    run.path = std::move(path).value();
  }
  run.stage = SceneStage::kDone;
  run.final_packing = packing_of(sim);
  run.wall_time_s = elapsed();
  run.steps = sim.step_count(), run.threaded_steps = sim.threaded_steps();
  return run;
}

}  // namespace grainfit
