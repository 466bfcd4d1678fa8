#pragma once
// What the `calibrate` command does between its arguments and its printout, as library calls the
// command and the Python module share: read the config and apply the command-line options
// (checked as the config is), hold the output folder's lock, run the stages, write the report.
#include <cstddef>
#include <string>

#include "grainfit/calibrate/report.hpp"

namespace grainfit::calibrate {

/// The command-line options of `calibrate`.
struct CalibrationOptions {
  bool quick = false;                   ///< --quick: the low-fidelity preset, into <output>-quick
  int parallel = 0;                     ///< --parallel N: DEM runs at once (0: the config's)
  std::size_t size_check_n_particles = 0;  ///< --size-check N (0: the config's)
};

/// The config with the options applied. Errors are bad input (exit status 2), with the message
/// the command prints: the file, the key, the value and what is allowed.
Result<CalibrationConfig> load_calibration(const std::string& file, const CalibrationOptions& options);

/// One calibration per output folder: an flock on <output>/.lock, which holds the process id,
/// from acquire() to the destruction of the lock. The kernel releases it when the process ends,
/// however it ends, so a killed run never leaves a stale lock and resumes at once.
class OutputFolderLock {
 public:
  /// Fails (bad input) when another calibration holds the folder (its process id in the
  /// message) or the folder cannot be made.
  static Result<OutputFolderLock> acquire(const std::string& dir);
  OutputFolderLock(OutputFolderLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
  OutputFolderLock& operator=(OutputFolderLock&& other) noexcept;
  OutputFolderLock(const OutputFolderLock&) = delete;
  ~OutputFolderLock();

 private:
  explicit OutputFolderLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

/// A finished calibration.
struct CalibrationRun {
  CalibrationResult result;
  RunInfo info;
  std::string summary;      ///< the tables `calibrate` prints (summary.txt)
  std::string report_json;  ///< the path of the report.json written
};

/// Runs the stages with `evaluator` and writes report.json, report.h5, the figures and
/// summary.txt into config.output_dir. `wall_time_s` so far (reading the config) is added to
/// the run's. Errors: the calibration could not finish, or its report not be written (exit 1).
Result<CalibrationRun> calibrate_and_report(const CalibrationConfig& config, Evaluator& evaluator, bool quick,
                                            double wall_time_s = 0);

}  // namespace grainfit::calibrate
