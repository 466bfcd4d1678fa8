#pragma once
// Centred finite differences (leapfrog) in translation and rotation, with optional Cundall
// local (non-viscous) damping. Each particle first gathers its contact forces from the pair
// table in row order (deterministic), then moves; positions are carried affinely with the cell.
#include <atomic>
#include <vector>

#include "grainfit/cell.hpp"
#include "grainfit/contacts.hpp"
#include "grainfit/forces.hpp"
#include "grainfit/particles.hpp"

namespace grainfit {

struct IntegrationResult {
  double kinetic_energy = 0;       ///< J, ½m·v² + ½J·ω² (fluctuating velocities, after the step)
  double max_speed2 = 0;           ///< m²/s², largest |v|² (divergence check)
  double max_displacement2 = 0;    ///< m², largest non-affine displacement since the list build
};

/// The integrator in parts, so that a caller can run it on a team with other work
/// (Simulation::step runs the contact pass and it in one WorkerTeam run: ContactPassTeam).
/// Construct it before the run, call run() on every thread of a team `if (team())` (or once
/// without one), and finish() after the run. integrate_particles() is exactly that, on an
/// OpenMP region. It reads the
/// pass's workspace and the resultants only in run(), so the pass may run between the
/// construction and run().
class AdvanceTeam {
 public:
  AdvanceTeam(Particles& particles, const PairTable& pairs, const PeriodicCell& cell, double dt, double damping,
              const std::vector<Vec3>& position_at_build, const Vec3& length_at_build, bool threaded,
              const ForceWorkspace* summed_by, StateMirror* mirror = nullptr);
  bool team() const { return team_; }
  /// Thread t of the nt of the team; with team() false thread 0 advances every particle and
  /// the others return.
  void run(int t, int nt);
  /// Two threads, on the second after its contact rows (ContactPassTeam), before run():
  /// advances the blocks of its particles that the first thread's remaining rows do not touch
  /// (ForceWorkspace::last_reader against `first_done`, the first thread's blocks done) until
  /// `stop` reaches `stop_at` (the first thread is done with its rows), keeping their old
  /// state. run() then skips them; undo() puts them back if the step must not advance. The
  /// result is the same bits either way. Nothing on other teams.
  void run_early(int t, int nt, const std::atomic<int>& first_done, const std::atomic<int>& stop, int stop_at);
  /// On every thread instead of run() when the step's forces fail its checks: the particles
  /// run_early() advanced are back where they were.
  void undo(int t);
  /// After the team (every thread's run), once: the blocks' sums, in block order.
  IntegrationResult finish();

  /// A thread's first piece of particles when its share starts inside a block: the
  /// kinetic-energy terms of its particles, in order, to be added to that block's sum after the
  /// piece before it, and the piece's maxima.
  struct alignas(64) Lead {  // one line each: the threads write their own
    std::size_t block = 0;
    std::vector<double> terms;
    IntegrationResult maxima;
  };

 private:
  void advance_blocks(int t, int nt, const std::atomic<int>* first_done, const std::atomic<int>* stop, int stop_at);
  static std::vector<Vec3>& early_state();  ///< the calling thread's copies of what run_early() moved
  Particles& particles_;
  const PairTable& pairs_;
  const PeriodicCell& cell_;
  double dt_, damping_;
  const std::vector<Vec3>& position_at_build_;
  Vec3 length_at_build_;
  const ForceWorkspace* summed_by_;
  StateMirror* mirror_;  ///< on two threads with mirror_->on: kept current (StateMirror)
  bool team_;
  std::vector<IntegrationResult> partial_;  ///< per particle block (kParticleBlock)
  std::vector<char> early_;  ///< per particle block: advanced by run_early() (team only)
  std::vector<Lead> leads_;  ///< per thread, omp_get_max_threads() of them (a team's size at most); none on one thread
};

/// Advances all particles by dt. `damping`: Cundall coefficient in [0, 1); 0 is exactly
/// undamped. `position_at_build` and `length_at_build` give the reference of the displacement
/// check of the Verlet list. `summed_by`: the workspace of the contact pass that already summed
/// (some of) the resultants into particles.force/torque; null: gather every particle.
IntegrationResult integrate_particles(Particles& particles, const PairTable& pairs,
                                      const PeriodicCell& cell, double dt, double damping,
                                      const std::vector<Vec3>& position_at_build,
                                      const Vec3& length_at_build, bool threaded = true,
                                      const ForceWorkspace* summed_by = nullptr);

}  // namespace grainfit
