#pragma once
// The paper's loading paths (§3, §4.2): drained triaxial compression (lateral stresses held at
// Pc, constant axial strain rate from the inertia number, no damping), undrained (isochoric:
// εv = 0 exactly, the effective path p′-q recorded) and constant-q (drained to q, then q held
// while p decreases, until failure). Axial direction z, compression positive in all outputs.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "grainfit/simulation.hpp"

namespace grainfit {

enum class PathKind { kDrained, kUndrained, kConstantQ };
const char* path_name(PathKind kind);

/// Drained loading (and constant-q's drained stage): the servo's health check.
struct DrainedOptions {
  /// When the largest |σ_k − target_k|/Pc over the stress-controlled axes, averaged over the
  /// records of the last window_eps of axial strain, exceeds this, the path ends with
  /// kNotConverged: the curve after it would be the servo's, not the sample's. Healthy runs
  /// (N 1,000–2,000, Table 2, 50–200 kPa) stay below 0.9 % at I ≤ 3e-3 and 2.7 % at I = 1e-2;
  /// a lost confinement goes to 100 % (σ3 → 0). experiments/results/fidelity has the runs.
  double max_confinement_error = 0.10;
  double window_eps = 5e-3;  ///< axial strain over which the servo error is averaged
  Status validate() const;
};

/// Undrained (isochoric) loading.
struct UndrainedOptions {
  /// Liquefaction stops the path (as failed) when p′ falls below this fraction of Pc.
  double liquefaction_fraction = 1e-3;
  /// A record with |εv| above this ends the path with kNotConverged. The three strain rates
  /// cancel exactly, so εv is round-off (measured below 1e-15); anything larger is a bug.
  double max_isochoric_error = 1e-9;
  Status validate() const;
};

/// Constant-q path (Fig. 12): drained to q, then q held while σ3 decreases, until failure.
struct ConstantQOptions {
  double q_target_Pa = 0;              ///< Pa, deviator held constant
  double unloading_rate_factor = 10;   ///< σ3 decreases at factor·Pc·ε̇ (Pa/s)
  double failure_strain = 0.05;        ///< axial strain after the q plateau that counts as failure
  Status validate() const;
};

/// What every path shares, and the settings of each (only the one of `kind` is used).
struct PathOptions {
  PathKind kind = PathKind::kDrained;
  double Pc_Pa = 80e3;                 ///< Pa, confining stress (lateral target; start of every path)
  double inertia_number = 1.65e-4;     ///< I = ε̇·d̄·sqrt(ρ/Pc) of the axial loading (§3)
  double eps_a_max = 0.30;             ///< axial strain at which the path ends
  double damping = 0.0;                ///< Cundall damping while shearing (the paper: none)
  double record_every_eps = 1e-3;      ///< axial strain between history records
  /// Largest lateral strain rate of the stress servo: lateral_rate_factor × the axial rate, but
  /// never below the rate of lateral_cap_inertia_number (I = ε̇·d̄·sqrt(ρ/Pc)). A cap that only
  /// scaled with the axial rate shrank with I: at I = 1e-4 a loose packing collapsed faster
  /// than the servo could strain it and lost its confinement (experiments/README.md).
  double lateral_rate_factor = 5;
  double lateral_cap_inertia_number = 5e-2;
  DrainedOptions drained;              ///< also constant-q's drained stage
  UndrainedOptions undrained;
  ConstantQOptions constant_q;

  Status validate() const;
};

struct HistoryRow {
  double eps_a = 0, eps_v = 0;                 ///< log strains, compression / contraction positive
  double q_Pa = 0, p_Pa = 0, sigma1_Pa = 0, sigma3_Pa = 0;
  double porosity = 0, coordination = 0, mechanical_coordination = 0;
  double unbalanced_force = 0, inertia_number = 0;
  double time_s = 0, wall_s = 0;
  std::uint64_t step = 0;
  int stage = 0;  ///< constant-q: 0 drained loading, 1 q held
  /// Largest |σ_k − target_k|/Pc over the servo's stress-controlled axes at this record.
  double servo_error = 0;
};

struct PathSummary {
  double n0 = 0;                 ///< porosity at the start of the path
  double phi_peak_deg = 0;       ///< φp, from the largest mobilised (σ1 − σ3)/(σ1 + σ3)
  double eps_a_at_peak = 0;
  double phi_residual_deg = 0;   ///< φ0, from the mean stresses over eps_a > residual window start
  double max_contraction = 0;    ///< largest εv
  double dilatancy_end = 0;      ///< −dεv/dεa over the last 5 % of axial strain (> 0: dilating)
  double q_peak_Pa = 0;
  bool failed = false;           ///< constant-q: runaway axial strain reached; undrained: liquefied
  /// The servo's health over the checked records (drained, constant-q before its plateau):
  /// largest |σ_k − target_k|/Pc over the stress-controlled axes. Undrained: 0.
  double max_servo_error = 0;
  double max_isochoric_error = 0;  ///< undrained: largest |εv| over the records; otherwise 0
  double failure_p_Pa = 0, failure_q_Pa = 0, failure_eps_a = 0;
};

struct PathResult {
  std::vector<HistoryRow> history;
  PathSummary summary;
  std::uint64_t steps = 0;
  double wall_time_s = 0;
};

/// Called at every record with the latest row; return false to abort the path.
using PathProgress = std::function<bool(const HistoryRow&)>;

/// Runs the path on a prepared sample (at equilibrium at Pc). The residual window start (in
/// axial strain) is used for φ0 in the summary.
Result<PathResult> run_path(Simulation& sim, const PathOptions& options, double residual_from_eps = 0.25,
                            const PathProgress& progress = {});

/// 1/s, the stress servo's largest lateral strain rate on a path whose axial strain rate is
/// `axial_rate`: lateral_rate_factor·axial_rate, never below the rate of the inertia number
/// lateral_cap_inertia_number at Pc.
double lateral_rate_cap(const Particles& particles, const PathOptions& options, double axial_rate);

/// Summary metrics from a history (used for simulated and experimental curves alike).
PathSummary summarise(const std::vector<HistoryRow>& history, double residual_from_eps);

}  // namespace grainfit
