// `dem run scene.json`: one virtual laboratory test (preparation and/or loading path), with
// progress on the terminal and results in the scene's output folder. Exit status: 0 done,
// 1 the simulation failed (diverged, no equilibrium), 2 bad input (nothing written).
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "run_outputs.hpp"

using namespace grainfit;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

int run_scene(const std::string& file, int threads, bool quiet) {
  auto scene_or = load_scene(file);
  if (!scene_or.ok()) {
    std::fprintf(stderr, "dem: %s\n", scene_or.status().message().c_str());
    return 2;
  }
  Scene scene = std::move(scene_or).value();
  if (threads > 0) scene.numerics.threads = threads;
  const auto t0 = std::chrono::steady_clock::now();
  RunRecord run;
  run.scene = &scene;

  Result<Simulation> sim_or = Status::Invalid("unset");
  if (scene.packing_file) {
    auto packing = load_packing(*scene.packing_file, "/packing");
    if (!packing.ok()) {
      // Name the scene and its key too: the packing file is only the value of 'packing_file'.
      std::fprintf(stderr, "dem: %s: key 'packing_file' = \"%s\" could not be loaded: %s\n", file.c_str(),
                   scene.packing_file->c_str(), packing.status().message().c_str());
      return 2;
    }
    Packing& p = packing.value();
    sim_or = Simulation::create(p.particles, p.cell, scene.model, scene.numerics, p.contacts);
  } else {
    auto cloud = make_cloud(scene.sample);
    if (!cloud.ok()) {
      std::fprintf(stderr, "dem: %s: %s\n", file.c_str(), cloud.status().message().c_str());
      return 2;
    }
    sim_or = Simulation::create(cloud.value().particles, cloud.value().cell, scene.model, scene.numerics);
  }
  if (!sim_or.ok()) {
    std::fprintf(stderr, "dem: %s: %s\n", file.c_str(), sim_or.status().message().c_str());
    return 2;
  }
  Simulation sim = std::move(sim_or).value();

  if (!scene.packing_file) {
    double last_print = -1;
    auto progress = [&](const PreparationRecord& r) {
      const double t = seconds_since(t0);
      if (!quiet && t - last_print > 1.0) {
        last_print = t;
        std::fprintf(stderr, "\r[%s] step %9llu  n %.4f  p %8.2f kPa  Uf %.2e  stress err %.1e  %6.1f s   ",
                     r.stage == 0 ? "compaction" : "release   ", static_cast<unsigned long long>(r.step), r.porosity,
                     r.p_Pa / 1e3, r.unbalanced_force, r.stress_error, t);
      }
      return true;
    };
    auto prep = prepare_sample(sim, scene.preparation, progress);
    if (!prep.ok()) {
      std::fprintf(stderr, "\ndem: preparation failed: %s\n", prep.status().message().c_str());
      return 1;
    }
    run.preparation = prep.value();
    run.prepared = true;
    run.prepared_packing = packing_of(sim);
    if (!quiet)
      std::fprintf(stderr, "\rprepared: n after compaction %.4f, n0 %.4f, %llu + %llu steps, %.1f s%30s\n",
                   run.preparation.porosity_after_compaction, run.preparation.porosity,
                   static_cast<unsigned long long>(run.preparation.compaction_steps),
                   static_cast<unsigned long long>(run.preparation.release_steps), run.preparation.wall_time_s, "");
  }

  if (scene.path) {
    const double eps_max = scene.path->eps_a_max;
    double last_print = -1;
    auto progress = [&](const HistoryRow& r) {
      const double t = seconds_since(t0);
      if (!quiet && (t - last_print > 1.0)) {
        last_print = t;
        const double frac = std::max(1e-9, r.eps_a / eps_max);
        const double left = r.wall_s * (1 - frac) / frac;
        std::fprintf(stderr, "\r[%s] eps_a %6.2f %%  q %8.2f kPa  eps_v %6.2f %%  %.0f steps/s  ~%.0f s left   ",
                     path_name(scene.path->kind), 100 * r.eps_a, r.q_Pa / 1e3, 100 * r.eps_v,
                     r.wall_s > 0 ? r.step / std::max(1e-9, t) : 0.0, left);
      }
      return true;
    };
    auto path = run_path(sim, *scene.path, scene.residual_from_eps, progress);
    if (!path.ok()) {
      std::fprintf(stderr, "\ndem: loading path failed: %s\n", path.status().message().c_str());
      return 1;
    }
    run.path = std::move(path).value();
    const PathSummary& m = run.path->summary;
    if (!quiet) std::fprintf(stderr, "\n");
    std::printf("%s: n0 %.4f  phi_p %.2f deg (eps_a %.2f %%)  phi_0 %.2f deg  max contraction %.2f %%  "
                "dilatancy at end %.3f  %llu steps  %.1f s%s\n",
                path_name(scene.path->kind), m.n0, m.phi_peak_deg, 100 * m.eps_a_at_peak, m.phi_residual_deg,
                100 * m.max_contraction, m.dilatancy_end, static_cast<unsigned long long>(run.path->steps),
                run.path->wall_time_s, m.failed ? "  (failed: liquefaction or runaway strain)" : "");
  }
  run.final_packing = packing_of(sim);
  run.wall_time_s = seconds_since(t0);
  if (Status s = write_outputs(run); !s) {
    std::fprintf(stderr, "dem: %s\n", s.message().c_str());
    return 1;
  }
  if (!quiet) std::fprintf(stderr, "wrote %s/{history.h5,curves.csv,curves.png} in %.1f s\n", scene.output_dir.c_str(), run.wall_time_s);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"grainfit dem: a virtual triaxial test from a JSON scene"};
  app.require_subcommand(1);
  auto* run = app.add_subcommand("run", "prepare a sample and/or run a loading path");
  std::string scene;
  int threads = 0;
  bool quiet = false;
  run->add_option("scene", scene, "scene file (JSON)")->required();
  run->add_option("--threads", threads, "OpenMP threads (results do not depend on it)")->check(CLI::Range(0, 1024));
  run->add_flag("--quiet", quiet, "no progress lines");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  return run_scene(scene, threads, quiet);
}
