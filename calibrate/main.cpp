// `calibrate sand.json`: the staged calibration of the paper's §4.1 against laboratory curves.
// Exit status: 0 done, 1 the calibration could not finish, 2 bad input (nothing written).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <optional>
#include <string>

#include "grainfit/calibrate/mpi_pool.hpp"
#include "grainfit/calibrate/run_calibration.hpp"
#include "grainfit/scene/scene.hpp"

using namespace grainfit;
using namespace grainfit::calibrate;

namespace {

/// Prints "calibrate: <message>" whole: a NUL byte in it (from a path in the config) would end
/// it early through printf's %s, so it is shown as \0.
void print_error(const std::string& message) {
  std::string line = "calibrate: ";
  for (const char ch : message) {
    if (ch == '\0') line += "\\0";
    else line += ch;
  }
  line += '\n';
  std::fwrite(line.data(), 1, line.size(), stderr);
}

}  // namespace

int main(int argc, char** argv) {
  // Under mpirun or srun, rank 0 runs the stages and owns the cache and the report, and the other
  // ranks compute its evaluations; a plain `calibrate` never starts MPI (mpi_pool.hpp).
  MpiPool pool(&argc, &argv);
  const bool root = pool.rank() == 0;
  CLI::App app{"grainfit calibrate: fit eta_r, phi_c and a preparation per density group (sigmaA or phi_c,comp) to triaxial tests"};
  std::string file, output;
  bool quick = false;
  int parallel = 0;
  std::size_t size_check = 0;
  app.add_option("config", file, "calibration file (sand.json)")->required();
  app.add_flag("--quick", quick, "low-fidelity preset (300 spheres, I = 1e-2): the whole pipeline in a few minutes");
  app.add_option("--parallel", parallel,
                 "DEM evaluations at once (default: the config's, 2); under mpirun the workers are the ranks")
      ->check(CLI::Range(1, 256));
  app.add_option("--size-check", size_check,
                 "after the fit, rerun the calibration tests with this many spheres (e.g. 10000) and report the size bias")
      ->check(CLI::Range(std::size_t{50}, std::size_t{5'000'000}));
  app.add_option("--output", output, "write into this folder instead of the config's 'output' (no -quick added)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = root ? app.exit(e) : e.get_exit_code();  // one message, not one per rank
    return code == 0 ? 0 : 2;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const CalibrationOptions options{quick, parallel, size_check};
  // Every rank parses the same config. Rank 0 first, and the workers one after another: reading
  // a config probes its output folder by creating and removing it, which must not overlap.
  std::optional<CalibrationConfig> config;
  std::optional<OutputFolderLock> lock;
  if (root) {
    auto config_or = load_calibration(file, options);
    if (!config_or.ok()) {
      print_error(config_or.status().message());
    } else {
      config = std::move(config_or).value();
      if (!output.empty()) {
        if (const std::string problem = output_folder_problem(output); !problem.empty()) {
          print_error("--output '" + output + "' " + problem);
          config.reset();
        } else {
          config->output_dir = output;
        }
      }
    }
    // One calibration per output folder: a second one would share its evaluations and files.
    if (config) {
      auto lock_or = OutputFolderLock::acquire(config->output_dir);
      if (!lock_or.ok()) {
        print_error(file + ": " + lock_or.status().message());
        config.reset();
      } else {
        lock.emplace(std::move(lock_or).value());
      }
    }
  }
  if (!pool.agree(config.has_value())) return 2;
  pool.in_turn([&] {
    auto config_or = load_calibration(file, options);
    if (!config_or.ok()) {
      // Rank 0 read the same file without trouble: this node sees other files. End the job.
      print_error("rank " + std::to_string(pool.rank()) + ": " + config_or.status().message());
      pool.abort(2);
    }
    config = std::move(config_or).value();
  });
  if (!root) {
    Evaluator worker(*config, "");  // computes only: the cache is rank 0's
    pool.serve([&](const std::string& job) { return worker.compute(job); });
    return 0;
  }
  pool.open();
  if (pool.distributed())
    std::fprintf(stderr, "calibrate: %s -> %s (%zu tests in %zu groups, N = %zu, I = %g, %d MPI workers)\n", file.c_str(),
                 config->output_dir.c_str(), config->tests.size(), config->groups.size(), config->fidelity.n_particles,
                 config->fidelity.inertia_number, pool.size() - 1);
  else
    std::fprintf(stderr, "calibrate: %s -> %s (%zu tests in %zu groups, N = %zu, I = %g, %d DEM runs at once)\n",
                 file.c_str(), config->output_dir.c_str(), config->tests.size(), config->groups.size(),
                 config->fidelity.n_particles, config->fidelity.inertia_number, config->optimiser.parallel);
  if (pool.distributed()) {
    // A suggestion, never applied: seeds_per_point is a setting of the calibration, so that the
    // same settings give the same answer on any K. Stages 2 and 3 ask for about 3 points per
    // calibration test at a time.
    std::size_t calibration_tests = 0;
    for (const LabTest& t : config->tests) calibration_tests += t.calibration() ? 1 : 0;
    const int per_batch = 3 * static_cast<int>(std::max<std::size_t>(1, calibration_tests));
    const int m = config->fidelity.seeds_per_point, fill = std::max(1, (pool.size() - 1) / per_batch);
    if (fill > m)
      std::fprintf(stderr,
                   "calibrate: the stages' batches have about %d shear runs (3 points x %zu calibration tests) and "
                   "fidelity.seeds_per_point is %d, so some of the %d workers will wait; seeds_per_point %d would "
                   "fill them and narrow the intervals\n",
                   per_batch, calibration_tests, m, pool.size() - 1, fill);
  }
  Evaluator evaluator(*config, config->output_dir + "/evaluations");
  evaluator.set_pool(&pool);
  const double setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto run = calibrate_and_report(*config, evaluator, quick, setup_s);
  pool.close();  // the workers are done: let them finish while the summary prints
  if (!run.ok()) {
    print_error(run.status().message());
    return 1;
  }
  std::printf("%s", run.value().summary.c_str());
  std::fprintf(stderr, "wrote %s/{report.json,report.h5,summary.txt,*.png}\n", config->output_dir.c_str());
  return 0;
}
