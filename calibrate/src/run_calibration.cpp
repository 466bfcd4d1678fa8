#include "grainfit/calibrate/run_calibration.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <thread>

#include "grainfit/scene/scene.hpp"

namespace grainfit::calibrate {

Result<CalibrationConfig> load_calibration(const std::string& file, const CalibrationOptions& options) {
  auto config_or = load_calibration_config(file);
  if (!config_or.ok()) return config_or.status();
  CalibrationConfig config = std::move(config_or).value();
  if (options.quick) {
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
    if (!problem.empty()) return Status::Invalid(file + ": " + problem);
  }
  if (options.parallel > 0) config.optimiser.parallel = options.parallel;
  if (options.size_check_n_particles > 0) config.fidelity.size_check_n_particles = options.size_check_n_particles;
  return config;
}

Result<OutputFolderLock> OutputFolderLock::acquire(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status::Invalid("cannot create the output folder " + dir + ": " + ec.message());
  const std::string path = (std::filesystem::path(dir) / ".lock").string();
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return Status::Invalid("cannot open the lock file " + path + " of the output folder: " + std::strerror(errno));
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
      return Status::Invalid("the output folder " + dir + " is in use by another calibration (process id " +
                             (pid.empty() ? std::string("unknown") : pid) + ", lock file " + path +
                             "); wait for it to finish, or give this one another 'output'");
    return Status::Invalid("cannot lock the output folder " + dir + " (" + path + "): " + std::strerror(e));
  }
  const std::string text = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size())) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    return Status::Invalid("cannot write the lock file " + path + ": " + why);
  }
  return OutputFolderLock(fd);
}

OutputFolderLock& OutputFolderLock::operator=(OutputFolderLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

OutputFolderLock::~OutputFolderLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the last descriptor releases the flock
}

Result<CalibrationRun> calibrate_and_report(const CalibrationConfig& config, Evaluator& evaluator, bool quick,
                                            double wall_time_s) {
  const auto t0 = std::chrono::steady_clock::now();
  auto result = run_calibration(config, evaluator);
  if (!result.ok()) return result.status();
  // Stopped from outside (Ctrl-C in Python): the stages ran on with failed runs, so there is no
  // answer to report; the finished evaluations are in the cache for the next run.
  if (evaluator.stopped())
    return Status::Error(ErrorCode::kNotConverged, "calibration stopped by the caller; the evaluations that finished "
                                                   "are in the cache, and the same call resumes from them");
  CalibrationRun run;
  run.result = std::move(result).value();
  run.info.wall_time_s = wall_time_s + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  run.info.new_evaluations = evaluator.new_evaluations();
  run.info.cached_evaluations = evaluator.cached_evaluations();
  run.info.reused_preparations = evaluator.reused_preparations();
  run.info.quick = quick;
  if (Status s = write_report(config, run.result, evaluator, run.info); !s) return s;
  run.summary = summary_text(config, run.result, run.info);
  run.report_json = (std::filesystem::path(config.output_dir) / "report.json").string();
  return run;
}

}  // namespace grainfit::calibrate
