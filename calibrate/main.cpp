// `calibrate sand.json`: the staged calibration of the paper's §4.1 against laboratory curves.
// Exit status: 0 done, 1 the calibration could not finish, 2 bad input (nothing written).
#include <CLI/CLI.hpp>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>
#include <thread>

#include "grainfit/calibrate/report.hpp"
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

/// Takes the lock of a calibration's output folder: an flock on <output>/.lock, which holds the
/// process id. The kernel releases it when the process ends, however it ends, so a killed run
/// never leaves a stale lock and resumes at once. Returns the open descriptor (kept for the life
/// of the process), or -1 with `problem` set: another calibration holds it, or the folder cannot
/// be made.
int lock_output_folder(const std::string& dir, std::string& problem) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    problem = "cannot create the output folder " + dir + ": " + ec.message();
    return -1;
  }
  const std::string path = (std::filesystem::path(dir) / ".lock").string();
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    problem = "cannot open the lock file " + path + " of the output folder: " + std::strerror(errno);
    return -1;
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    std::string pid;
    if (e == EWOULDBLOCK) {
      // The holder writes its pid right after taking the lock: give it a moment if it is empty.
      for (int attempt = 0; attempt < 20 && pid.empty(); ++attempt) {
        char buf[32] = {};
        const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
        for (ssize_t i = 0; i < n && buf[i] >= '0' && buf[i] <= '9'; ++i) pid += buf[i];
        if (pid.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
    ::close(fd);
    if (e == EWOULDBLOCK)
      problem = "the output folder " + dir + " is in use by another calibration (process id " +
                (pid.empty() ? std::string("unknown") : pid) + ", lock file " + path +
                "); wait for it to finish, or give this one another 'output'";
    else
      problem = "cannot lock the output folder " + dir + " (" + path + "): " + std::strerror(e);
    return -1;
  }
  const std::string text = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size())) {
    problem = "cannot write the lock file " + path + ": " + std::strerror(errno);
    ::close(fd);
    return -1;
  }
  return fd;
}

}  // namespace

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
    print_error(config_or.status().message());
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
    if (problem.empty()) {
      problem = output_folder_problem(config.output_dir);
      if (!problem.empty()) problem = "--quick writes into '" + config.output_dir + "' (key 'output' + \"-quick\"), which " + problem;
    }
    if (!problem.empty()) {
      print_error(file + ": " + problem);
      return 2;
    }
  }
  if (parallel > 0) config.optimiser.parallel = parallel;
  if (size_check > 0) config.fidelity.size_check_n_particles = size_check;
  // One calibration per output folder: a second one would share its evaluations and files.
  std::string lock_problem;
  if (lock_output_folder(config.output_dir, lock_problem) < 0) {
    print_error(file + ": " + lock_problem);
    return 2;
  }
  std::fprintf(stderr, "calibrate: %s -> %s (%zu tests in %zu groups, N = %zu, I = %g, %d DEM runs at once)\n",
               file.c_str(), config.output_dir.c_str(), config.tests.size(), config.groups.size(),
               config.fidelity.n_particles, config.fidelity.inertia_number, config.optimiser.parallel);
  Evaluator evaluator(config, config.output_dir + "/evaluations");
  auto result = run_calibration(config, evaluator);
  if (!result.ok()) {
    print_error(result.status().message());
    return 1;
  }
  RunInfo info;
  info.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  info.new_evaluations = evaluator.new_evaluations();
  info.cached_evaluations = evaluator.cached_evaluations();
  info.quick = quick;
  if (Status s = write_report(config, result.value(), evaluator, info); !s) {
    print_error(s.message());
    return 1;
  }
  std::printf("%s", summary_text(config, result.value(), info).c_str());
  std::fprintf(stderr, "wrote %s/{report.json,report.h5,summary.txt,*.png}\n", config.output_dir.c_str());
  return 0;
}
