// `calibrate sand.json`: the staged calibration of the paper's §4.1 against laboratory curves.
// Exit status: 0 done, 1 the calibration could not finish, 2 bad input (nothing written).
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>

#include "grainfit/calibrate/report.hpp"
#include "grainfit/scene/scene.hpp"

using namespace grainfit;
using namespace grainfit::calibrate;

int main(int argc, char** argv) {
  CLI::App app{"grainfit calibrate: fit eta_r, phi_c and a preparation per density group (sigmaA or phi_c,comp) to triaxial tests"};
  std::string file;
  bool quick = false;
  int parallel = 0;
  std::size_t size_check = 0;
  app.add_option("config", file, "calibration file (sand.json)")->required();
  app.add_flag("--quick", quick, "low-fidelity preset (300 spheres, I = 1e-2): the whole pipeline in a few minutes");
  app.add_option("--parallel", parallel, "DEM evaluations at once (default: the config's, 2)")->check(CLI::Range(1, 256));
  app.add_option("--size-check", size_check,
                 "after the fit, rerun the calibration tests with this many spheres (e.g. 10000) and report the size bias")
      ->check(CLI::Range(std::size_t{50}, std::size_t{5'000'000}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto config_or = load_calibration_config(file);
  if (!config_or.ok()) {
    std::fprintf(stderr, "calibrate: %s\n", config_or.status().message().c_str());
    return 2;
  }
  CalibrationConfig config = std::move(config_or).value();
  if (quick) {
    apply_quick_preset(config);
    config.output_dir += "-quick";
    // The preset changes the particle number and the folder: check them as the config was.
    SampleOptions so = config.sample;
    so.n_particles = config.fidelity.n_particles;
    std::string problem = cell_size_problem(so, SimulationOptions{}.skin_per_diameter);
    if (!problem.empty()) problem = "--quick uses " + std::to_string(so.n_particles) + " spheres, which " + problem.substr(2);
    if (problem.empty()) problem = output_folder_problem(config.output_dir);
    if (!problem.empty()) {
      std::fprintf(stderr, "calibrate: %s: %s\n", file.c_str(), problem.c_str());
      return 2;
    }
  }
  if (parallel > 0) config.optimiser.parallel = parallel;
  if (size_check > 0) config.fidelity.size_check_n_particles = size_check;
  std::fprintf(stderr, "calibrate: %s -> %s (%zu tests in %zu groups, N = %zu, I = %g, %d DEM runs at once)\n",
               file.c_str(), config.output_dir.c_str(), config.tests.size(), config.groups.size(),
               config.fidelity.n_particles, config.fidelity.inertia_number, config.optimiser.parallel);
  Evaluator evaluator(config, config.output_dir + "/evaluations");
  auto result = run_calibration(config, evaluator);
  if (!result.ok()) {
    std::fprintf(stderr, "calibrate: %s\n", result.status().message().c_str());
    return 1;
  }
  RunInfo info;
  info.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  info.new_evaluations = evaluator.new_evaluations();
  info.cached_evaluations = evaluator.cached_evaluations();
  info.quick = quick;
  if (Status s = write_report(config, result.value(), evaluator, info); !s) {
    std::fprintf(stderr, "calibrate: %s\n", s.message().c_str());
    return 1;
  }
  std::printf("%s", summary_text(config, result.value(), info).c_str());
  std::fprintf(stderr, "wrote %s/{report.json,report.h5,summary.txt,*.png}\n", config.output_dir.c_str());
  return 0;
}
