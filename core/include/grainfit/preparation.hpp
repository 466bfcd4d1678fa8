#pragma once
// Sample preparation of §3.3 (Figs. 6-7): isotropic stress-controlled compaction of the loose
// cloud to Pc, with adhesion σA (looser samples, the moist-tamping analogue) or a lowered
// friction φc,comp (lubrication, denser samples) or neither; then release (adhesion off,
// friction restored) and a new equilibrium at Pc.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "grainfit/servo.hpp"
#include "grainfit/simulation.hpp"

namespace grainfit {

struct CompactionOptions {
  double Pc_Pa = 80e3;                 ///< Pa, isotropic confining stress
  double sigmaA_Pa = 0;                ///< Pa, adhesion during compaction (eq. 6); 0 = none
  std::optional<double> friction_comp_rad;  ///< rad, φc,comp during compaction (lubrication)
  double stress_tolerance = 1e-3;      ///< max |σii − Pc|/Pc at equilibrium
  double uf_tolerance = 1e-3;          ///< Uf at equilibrium (the paper's 1e-3)
  double damping = 0.2;                ///< Cundall damping while preparing (the YADE twin's 0.2)
  /// Inertia numbers that set the servo's rate limit: fast while the cloud is loose, slow
  /// once the stress has built up (p > percolation_fraction·Pc).
  double fast_inertia_number = 1e-2;
  double slow_inertia_number = 1e-3;
  double percolation_fraction = 0.5;
  std::uint64_t release_min_steps = 2000;  ///< steps after adhesion removal before equilibrium may be declared
  std::uint64_t max_steps = 3'000'000;     ///< per stage; beyond it kNotConverged
  int check_interval = 100;                ///< steps between equilibrium checks and history records

  Status validate() const;
};

struct PreparationRecord {
  int stage = 0;  ///< 0: compaction, 1: release
  std::uint64_t step = 0;
  double time_s = 0, porosity = 0, unbalanced_force = 0, p_Pa = 0, coordination = 0, stress_error = 0;
};

struct PreparationResult {
  double porosity_after_compaction = 0;  ///< n at the end of compaction (adhesion still on)
  double porosity = 0;                   ///< n0 after release and re-equilibration
  std::uint64_t compaction_steps = 0, release_steps = 0;
  double wall_time_s = 0;
  std::vector<PreparationRecord> history;
};

/// Called at every check with the latest record; return false to abort.
using PreparationProgress = std::function<bool(const PreparationRecord&)>;

/// Runs compaction and release on `sim` (its contact model carries the friction φc to restore
/// and the rest of the law). Leaves the simulation at equilibrium at Pc, adhesion off, damping
/// as set in its options afterwards, velocity gradient zero and strain origin reset.
Result<PreparationResult> prepare_sample(Simulation& sim, const CompactionOptions& options,
                                         const PreparationProgress& progress = {});

/// Velocity gradient (1/s) for an inertia number I at mean stress p: ε̇ = I / (d̄·sqrt(ρ/p)).
double strain_rate_for_inertia(const Particles& particles, double inertia_number, double p_Pa);

}  // namespace grainfit
