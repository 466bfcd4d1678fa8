#pragma once
// One DEM evaluation: parameters → preparation → loading path → metrics and curves. Results
// are cached on disk, one JSON file per evaluation written atomically (temporary + rename), so
// a killed calibration resumes without redoing any finished run. Independent evaluations run
// in parallel, one core each (threads of this process, or the ranks of an MPI pool); a failed
// run (divergence, no equilibrium) is a normal result. With `fidelity.seeds_per_point` m > 1
// every request is m runs at derived seeds (seed_mean.hpp), each cached as its own evaluation,
// and the stages get their mean.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "grainfit/calibrate/config.hpp"
#include "grainfit/calibrate/prepared_cache.hpp"

namespace grainfit::calibrate {

struct Params {
  double eta_r = 0;      ///< rolling friction ηr (eq. 3)
  double knob = 0;       ///< density knob k ∈ [−1, 1] (see DensityKnob)
  double phi_c_deg = 30; ///< contact friction φc
};

/// What the knob means in preparation terms.
struct PreparationSettings {
  double sigmaA_kPa = 0;
  double phi_c_comp_deg = 0;  ///< equals φc when not lubricated
};
PreparationSettings knob_to_preparation(const DensityKnob& knob, const Params& p);

/// Where a simulation of test t stops: its largest strain as a logarithmic strain, in %.
double shear_end_log_pct(const LabTest& t);

struct EvalRequest {
  Params params;
  const LabTest* test = nullptr;  ///< its Pc, kind and strain range (and measure) set the run
  DensityKnob knob;               ///< the test's group's knob
  std::uint64_t seed = 1;
  /// Compaction and release only, no shear: the density a preparation reaches (a cheap run).
  bool prepare_only = false;
  std::size_t n_particles = 0;    ///< 0: the fidelity's; else this many (the size check)
  std::string stage;  ///< for the report: "eta_r", "density", "phi_c", "uncertainty", "validation", ...
  std::string group;  ///< for the report
};

struct EvalResult {
  std::string key;  ///< hash of everything that determines the run
  std::string stage, test, group;
  Params params;
  bool prepare_only = false;
  std::size_t n_particles = 0;
  std::uint64_t seed = 1;
  double Pc_kPa = 0;
  std::string kind;
  bool ok = false;
  std::string error;
  double n_after_compaction = 0, n0 = 0;
  double phi_peak_deg = 0, phi_residual_deg = 0, max_contraction_pct = 0, q_peak_kPa = 0;
  /// The shear's servo health (PathSummary): % of Pc for drained, |εv| for undrained.
  double max_servo_error_pct = 0, max_isochoric_error = 0;
  std::vector<double> eps_a_pct, q_kPa, eps_v_pct, p_kPa;
  double wall_s = 0;
  std::uint64_t steps = 0;
  bool from_cache = false;
};

std::string to_json_text(const EvalResult& r);
Result<EvalResult> eval_from_json_text(const std::string& text);

class MpiPool;

class Evaluator {
 public:
  Evaluator(const CalibrationConfig& config, std::string cache_dir);
  /// Runs (or reads from the cache) every request, at most `parallel` DEM runs at once, or on
  /// the pool's workers when one is set and has more than one rank. Results come back in
  /// request order; with seeds_per_point m > 1, each is the mean of its m seeds' runs.
  std::vector<EvalResult> run(const std::vector<EvalRequest>& requests);
  /// Rank 0 of an MPI pool: evaluations go to its workers (nullptr: threads of this process).
  void set_pool(MpiPool* pool) { pool_ = pool; }
  /// A worker rank's job: a request made by request_to_text → to_json_text of its result. The
  /// run is the very one a serial evaluator makes; a request that cannot be read comes back as
  /// a failed result.
  std::string compute(const std::string& request_text) const;
  /// DEM runs made by this process (or its pool's workers).
  int new_evaluations() const { return new_evaluations_; }
  /// Distinct evaluations read from the cache that an earlier process had stored.
  int cached_evaluations() const { return static_cast<int>(from_disk_.size()); }
  const std::vector<EvalResult>& all() const { return all_; }
  /// Runs of this process that started from a sample it had prepared for an earlier run
  /// (prepared_cache.hpp) instead of preparing their own.
  int reused_preparations() const { return reused_preparations_.load(); }

  /// The cache key of a request (exposed for tests).
  std::string key_of(const EvalRequest& r) const;

  /// The most shear runs the caller will ask for (the stages' evaluation budget): with it, each
  /// finished run also prints the calibration's progress, elapsed time and an upper bound on the
  /// time left from the measured per-run times. 0: no such line.
  void set_budget(int shear_runs) { budget_ = shear_runs; }

  /// Asks every running evaluation to stop at its next record, and the ones not started not to
  /// start (from another thread, e.g. a Ctrl-C watcher). Stopped runs come back failed and are
  /// not cached, so a later run computes them; the caller should not trust what follows.
  void request_stop() { stop_ = true; }
  bool stopped() const { return stop_; }

  /// Called after each finished DEM run with (runs finished so far in this batch, batch size).
  void set_progress(std::function<void(const EvalResult&, int, int)> f) { progress_ = std::move(f); }

 private:
  EvalResult simulate(const EvalRequest& r) const;
  /// The sample `r` shears: prepared now, or kept from an earlier run with the same preparation.
  Result<std::shared_ptr<const PreparedSample>> prepared_sample(const EvalRequest& r) const;
  /// One run per request (no seed expansion): the cache, then threads or the pool.
  std::vector<EvalResult> run_each(const std::vector<EvalRequest>& requests);
  /// Keys, stores and announces a finished run; `finished` counts this batch's runs.
  void finish(const EvalRequest& req, EvalResult& r, int finished, int total);
  const CalibrationConfig& config_;
  /// Samples this process has prepared, for the runs that ask for them again (in a worker
  /// rank, the ones that rank prepared).
  mutable PreparedCache prepared_;
  mutable std::atomic<int> reused_preparations_{0};
  MpiPool* pool_ = nullptr;
  /// Test hook (GRAINFIT_TEST_ABORT_AFTER=n): end the job after n stored runs; 0: never.
  int abort_after_ = 0, stored_ = 0;
  std::string cache_dir_;
  int new_evaluations_ = 0;
  std::set<std::string> produced_, from_disk_;
  std::vector<EvalResult> all_;
  std::mutex print_mutex_;
  std::function<void(const EvalResult&, int, int)> progress_;
  std::atomic<bool> stop_{false};
  int budget_ = 0;
  int shear_runs_done_ = 0;         // new and cached shear runs this process has handed back
  double shear_run_wall_s_ = 0;     // sum over the new shear runs, for the ETA
  int shear_runs_timed_ = 0;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
};

}  // namespace grainfit::calibrate
