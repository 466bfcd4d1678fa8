#pragma once
// One DEM state and its step: contact pass → integrate particles → deform cell → (rebuild the
// Verlet list, refresh the time step when due). Loading paths drive the cell's velocity
// gradient between steps; the simulation knows nothing of servos.
#include <cstdint>

#include "grainfit/cell.hpp"
#include "grainfit/contacts.hpp"
#include "grainfit/forces.hpp"
#include "grainfit/integrator.hpp"
#include "grainfit/material.hpp"
#include "grainfit/measure.hpp"
#include "grainfit/neighbors.hpp"
#include "grainfit/particles.hpp"
#include "grainfit/status.hpp"
#include "grainfit/timestep.hpp"
#include "grainfit/worker_team.hpp"

namespace grainfit {

/// How the two threads of a team share the particles at their boundary (issue 12, session 18;
/// StateMirror in forces.hpp). The same bits every way.
enum class TeamExchange {
  kAutomatic,  ///< on two threads, both ways are timed in the thread probe and the faster kept
  kInPlace,    ///< both threads read the particles' arrays: the faster where the CPUs share a cache
  kMirror,     ///< two threads: the first reads its own copy, the faster where the CPUs share none
};

struct SimulationOptions {
  /// Fraction of the eq. 20 bound used as the time step (the paper uses 0.8).
  double dt_safety = 0.8;
  /// How the critical step is estimated; kNormalOnly exists to show where it fails.
  TimestepMethod timestep_method = TimestepMethod::kEq20;
  /// s; > 0 fixes the time step instead of estimating it.
  double fixed_dt_s = 0.0;
  /// Steps between two eq. 20 updates (also refreshed after every list rebuild).
  int timestep_interval = 50;
  /// Cundall local damping coefficient in [0, 1); 0 is exactly undamped.
  double damping = 0.0;
  /// Verlet skin as a fraction of the mean diameter.
  double skin_per_diameter = 0.1;
  /// Threads for the step (its WorkerTeam's size); 0 keeps the OpenMP default
  /// (omp_get_max_threads()). Results do not depend on it.
  int threads = 0;
  /// Systems with fewer pair-table rows stay on one thread (tests set 0 to allow the threaded
  /// path at any size). Above it, with adaptive_threads, each mode is timed and the faster kept.
  std::size_t min_rows_for_threads = 4096;
  /// Time a few steps on one thread and a few on the team every `thread_probe_interval` steps,
  /// and run on whichever was faster. Where threads win depends on the size and on what else
  /// the cores are doing (on this 2-core machine: 1.4× at 10,000 spheres on idle cores, slower
  /// than one thread at 2,000, and 3-7× slower at 10,000 while other jobs ran), so it is
  /// measured rather than fixed. Results are bit-identical either way. false: always use the
  /// team above min_rows_for_threads.
  bool adaptive_threads = true;
  int thread_probe_interval = 1000;
  /// On a team of two threads: the particles at their boundary through the particles' arrays,
  /// or the first thread's copy of them (TeamExchange). kAutomatic times both in each probe,
  /// with adaptive_threads or without (then only the two team ways). On this machine (2 vCPUs of
  /// an AMD EPYC, N = 10,000, two threads; README, "Two threads"): the copy 20.7 against 22.0 ns
  /// per particle-step where the vCPUs share no cache, 19.4 against 18.0 where they do (where
  /// the automatic way itself costs 0.45 ns against in place forced).
  TeamExchange team_exchange = TeamExchange::kAutomatic;
  /// Divergence guards: largest overlap / min radius, and largest travel per step / min radius.
  double max_overlap_ratio = 0.5;
  double max_step_travel_ratio = 0.2;

  Status validate() const;
};

class Simulation {
 public:
  /// Validates everything (model, options, particles, cell size) and builds the first list.
  /// `history` (rows sorted by (i, j), e.g. the contacts of a saved packing) is carried into it.
  static Result<Simulation> create(Particles particles, PeriodicCell cell, ContactModel model,
                                   SimulationOptions options = {}, PairTable history = {});

  /// One time step. Returns kDiverged (with the likely cause) when the state blew up.
  Status step();
  /// `steps` steps, stopping at the first error.
  Status run(std::uint64_t steps);

  // Controls between steps.
  /// Contacts forming from now on are adhesive with σA = model().sigmaA_Pa (eqs. 6-8).
  void enable_adhesion() { adhesion_on_ = true; }
  /// Adhesion off for all existing contacts at once and for new ones (§3.3, step 3).
  void disable_adhesion();
  bool adhesion_on() const { return adhesion_on_; }
  /// Changes the contact model between steps (e.g. restore φc after lubrication).
  Status set_model(const ContactModel& model);
  void set_velocity_gradient(const Vec3& d) { cell_.velocity_gradient = d; }
  /// Replaces the options (validated). The time step is refreshed now if dt_safety,
  /// timestep_method or fixed_dt_s changed; other options leave the trajectory as it was (the
  /// threading options give the same bits in any case; a new skin applies from the next list
  /// rebuild, a new timestep_interval from the next refresh).
  Status set_options(const SimulationOptions& options);
  /// Cundall damping coefficient from now on (validated range [0, 1)).
  Status set_damping(double damping);
  /// Forces a time step refresh now (after changing stiffness parameters, say).
  void refresh_timestep();
  /// Zeroes all velocities (translational and angular).
  void stop_motion();

  // State.
  const Particles& particles() const { return particles_; }
  /// Radii changed here are seen at the next list rebuild, by the neighbour list and by the
  /// travel check (which reads the smallest radius found then).
  Particles& mutable_particles() {
    mirror_fresh_ = false;  // the first thread's copy is refreshed before its next use
    return particles_;
  }
  const PeriodicCell& cell() const { return cell_; }
  PeriodicCell& mutable_cell() { return cell_; }
  const PairTable& pairs() const { return pairs_; }
  PairTable& mutable_pairs() { return pairs_; }
  const ContactModel& model() const { return model_; }
  const SimulationOptions& options() const { return options_; }
  double dt() const { return dt_; }
  double time() const { return time_; }
  std::uint64_t step_count() const { return steps_; }
  const CriticalTimestep& critical() const { return critical_; }
  std::size_t rebuild_count() const { return neighbors_.rebuild_count(); }
  /// Whether the last step ran on the team (see SimulationOptions::adaptive_threads).
  bool threaded_last_step() const { return threaded_last_step_; }
  /// The contact pass's workspace after the last step (ForceWorkspace::rows_seconds: each
  /// thread's time on its rows).
  const ForceWorkspace& force_workspace() const { return force_workspace_; }
  /// Steps that ran on the team so far (the rest ran on one thread).
  std::uint64_t threaded_steps() const { return threaded_steps_; }
  /// Of those, the steps whose first thread read its own copy of the state (TeamExchange).
  std::uint64_t mirrored_steps() const { return mirrored_steps_; }

  /// Love-Weber stress of the last contact pass (Pa, compression positive).
  Sym3 stress() const;
  /// Servo stiffness estimate dσ_kk/dε_kk (Pa) of the last contact pass.
  Vec3 stiffness_estimate() const;
  double kinetic_energy() const { return last_integration_.kinetic_energy; }
  const ForcePassResult& last_force_pass() const { return last_forces_; }
  Measurements measure() const;

 private:
  Simulation() = default;
  Status rebuild_list();
  void update_timestep();
  /// The persistent team when the current (or last) step runs threaded, else null.
  WorkerTeam* team_workers();

  Particles particles_;
  PeriodicCell cell_;
  ContactModel model_;
  SimulationOptions options_;
  PairTable pairs_;
  NeighborList neighbors_;
  CriticalTimestep critical_;
  ForcePassResult last_forces_;
  ForceWorkspace force_workspace_;
  WorkerTeamSlot workers_;  // the team of its threaded steps, rebuilds and time steps
  IntegrationResult last_integration_;
  double min_radius_at_build_ = 0;  // m, the travel check's scale, found at each list rebuild
  bool adhesion_on_ = false;
  double dt_ = 0;
  double time_ = 0;
  std::uint64_t steps_ = 0;
  int steps_since_timestep_ = 0;
  bool threaded_last_step_ = false;
  std::uint64_t threaded_steps_ = 0;
  std::uint64_t mirrored_steps_ = 0;
  bool mirror_fresh_ = false;  // force_workspace_.mirror holds the particles' state now
  // How a step runs: the modes the probe compares (adaptive threading, TeamExchange).
  enum class StepMode { kOneThread, kTeamInPlace, kTeamMirror };
  /// The modes open to this step, the probe's order; returns their count.
  int step_modes(StepMode (&modes)[3]) const;
  // The next probe's first step, and per-step times (s) of the probe's steps, kProbeSteps in
  // each of the modes open, in order.
  // Each mode's first kProbeWarmup steps are not counted: the steps after a change of mode
  // carry its transition (a refresh of the copy; which core holds which lines), which made a
  // team way look up to 7 % faster or slower than it runs (the two ways differ by ~7 % where
  // the vCPUs share no cache).
  static constexpr int kProbeSteps = 8;
  static constexpr int kProbeWarmup = 4;
  static constexpr int kSlowStepsToGiveUp = 4;  // team steps in a row slower than one thread's
  std::uint64_t next_thread_probe_ = 20;
  int probe_index_ = -1;  // < 0: not probing; else the probe's step
  double probe_time_[3][kProbeSteps] = {};
  StepMode preferred_ = StepMode::kTeamInPlace;  // the last probe's fastest
  double serial_step_s_ = 0;  // the last probe's one-thread step (s); 0: none timed
  int slow_team_steps_ = 0;   // consecutive team steps slower than that
};

}  // namespace grainfit
