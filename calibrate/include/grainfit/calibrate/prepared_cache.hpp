#pragma once
// Prepared samples kept in memory for the runs that ask for them again. A calibration asks for
// the same preparation more than once: a shear run after the preparation-only run at its point
// (the density stages find the knob with preparation-only runs, then shear at it), or two tests
// of one group at one Pc (the final drained run and the undrained validation). The preparation
// is most of such a run (about 11,000 of 17,000 steps at N = 2,000), so the second run starts
// from a copy of the first's prepared Simulation. The copy holds the whole state (particles,
// contact history, neighbour list, time-step schedule), so its shear gives the same bits as a
// shear after a fresh preparation (tests/calibrate/test_evaluator.cpp).
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "grainfit/simulation.hpp"

namespace grainfit::calibrate {

/// A sample as prepare_sample() left it: at rest at Pc, strains reset.
struct PreparedSample {
  Simulation sim;
  double n_after_compaction = 0;  ///< porosity after the compaction (step 2)
  double n0 = 0;                  ///< porosity after the release (step 3)
  std::uint64_t steps = 0;        ///< compaction + release steps
};

/// Oldest entries go first once the entries' estimated size passes the budget. Thread-safe.
class PreparedCache {
 public:
  explicit PreparedCache(std::size_t max_bytes = std::size_t{256} << 20) : max_bytes_(max_bytes) {}
  /// The sample stored under `key`, or null.
  std::shared_ptr<const PreparedSample> find(const std::string& key) const;
  /// Stores `sample` under `key` (a key already there keeps its sample).
  void insert(const std::string& key, std::shared_ptr<const PreparedSample> sample);
  std::size_t size() const;
  /// Bytes a prepared sample takes, estimated from its particles and pair rows (the state's
  /// arrays: about 230 B per particle with the neighbour list's copies, 160 B per row).
  static std::size_t estimated_bytes(const Simulation& sim);

 private:
  mutable std::mutex mutex_;
  std::deque<std::pair<std::string, std::shared_ptr<const PreparedSample>>> entries_;  // oldest first
  std::size_t bytes_ = 0, max_bytes_;
};

}  // namespace grainfit::calibrate
