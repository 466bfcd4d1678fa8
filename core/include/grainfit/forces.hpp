#pragma once
// The contact pass: for every row of the pair table, the geometry across the periodic
// boundary, the relative motion with the affine part D·branch, then the contact law. Each
// row's forces are stored in the table; particles gather them afterwards (integrator), so the
// pass has no write conflicts and every sum has a fixed order.
//
// With a ForceWorkspace the pass also sums each particle's resultant as it goes (a scatter in
// row order), so that the integrator need not gather: rows are sorted by (i, j), hence every
// row in which k is j comes before every row in which k is i, and adding a particle's
// contributions while walking the rows adds them in exactly the order of the gather (row order,
// starting from +0). Rows that do not touch contribute ±0, which leaves such a sum unchanged,
// so skipping them is exact. The resultants are therefore bit-identical either way.
#include <atomic>
#include <cstdint>
#include <utility>
#include <vector>

#include "grainfit/cell.hpp"
#include "grainfit/contacts.hpp"
#include "grainfit/material.hpp"
#include "grainfit/particles.hpp"
#include "grainfit/team_barrier.hpp"

namespace grainfit {

struct ForcePassResult {
  Sym3 stress_sum;          ///< N·m, Σ F⊗branch over contacts (÷V: Love-Weber, compression +)
  Vec3 stiffness_sum;       ///< N·m, Σ Kn·(n_k·branch_k)² per axis: the servo's stiffness estimate
  double max_overlap_ratio = 0;  ///< max δn / min(R1, R2)
  std::size_t touching = 0; ///< contacts after the pass
  std::size_t lost = 0;     ///< contacts lost in the pass
};

/// Two threads on CPUs that share no cache (issue 12, session 18): the first thread's own copy of
/// every particle's centre, velocity and spin, which its rows read instead of the particles'
/// arrays. The first thread's integrator writes its particles' new state into it as well; the
/// second writes the particles the first thread's rows read (`groups`) past the cache
/// (non-temporal stores), so that neither core's stores wait on lines the other holds, and the
/// first thread reads them back from memory in order (read_remote). Same values, so the same
/// bits. Where the CPUs share a cache the transfers through it are cheaper than the round trip
/// through memory, and the particles' own arrays are read (SimulationOptions::team_exchange).
struct StateMirror {
  StateMirror() = default;
  /// A copy starts without the state (its owner refreshes it before use: Simulation::step):
  /// copied along with a Simulation, the copy's 3 × N vectors, allocated between the copy's
  /// particle arrays, moved those arrays in memory, and the first thread's rows at N = 2,000
  /// then took 3 µs a step longer in place (two threads, bench_step's copies).
  StateMirror(const StateMirror& other) : on(other.on), groups(other.groups) {}
  StateMirror& operator=(const StateMirror& other) {
    on = other.on;
    groups = other.groups;
    x.clear();
    v.clear();
    w.clear();
    return *this;
  }
  StateMirror(StateMirror&&) = default;
  StateMirror& operator=(StateMirror&&) = default;
  /// For the next pass and integration, set by their caller: the first of two threads reads the
  /// copy. The caller keeps it current: refresh() wherever the particles changed other than by
  /// such a step (a step on one thread or in place, a list rebuild, a change from outside) or
  /// the copy is empty.
  bool on = false;
  std::vector<Vec3> x, v, w;
  /// Per 8 particles: 1 when a row of the first thread reads one of them and the second thread
  /// advances it. Derived with the pass's marks (two threads).
  std::vector<std::uint8_t> groups;
  void refresh(const Particles& particles) {
    x = particles.position;
    v = particles.velocity;
    w = particles.angular_velocity;
  }
};

/// One staged resultant handed from the first of two threads to the second: force, then torque,
/// padded to a cache line, so that the first thread writes whole lines past its cache.
struct alignas(64) StagedSlot {
  double force[3];
  double torque[3];
  double pad[2];
  Vec3 force_sum() const { return {force[0], force[1], force[2]}; }
  Vec3 torque_sum() const { return {torque[0], torque[1], torque[2]}; }
};

/// Two threads with the first thread's copy of the state (StateMirror::on): where the first
/// thread's rows add to particles the second thread advances (those of its last rows and of the
/// periodic wrap, ~800 of 10,000), the first thread sums them in arrays of its own and hands
/// each sum over, once its last row adding to it is done, past the cache (non-temporal stores
/// into `mail`); the second thread starts those particles' resultants from there: the sums it
/// continues (ForceWorkspace::wait_for_first) before its block that does, the integrator the
/// ones it completes (ForceWorkspace::unsummed). In place, the first thread's adds fetched
/// those lines from the second core, after it had zeroed them, and the second fetched them back.
/// The sums are the same sequences of additions from +0, so the same bits. Derived with the
/// pass's marks on two threads.
struct StagedSums {
  StagedSums() = default;
  /// A copy starts underived (version 0): the copy's first team pass derives it with the marks,
  /// as a StateMirror's copy starts empty (whose arrays, copied between a copied Simulation's
  /// particle arrays, moved those and slowed the pass: session 18).
  StagedSums(const StagedSums&) {}
  StagedSums& operator=(const StagedSums&) {
    *this = StagedSums{};
    return *this;
  }
  StagedSums(StagedSums&&) = default;
  StagedSums& operator=(StagedSums&&) = default;
  std::uint64_t version = 0;  ///< PairTable::gather_version it was derived for (0: none)
  std::uint32_t first = 0;    ///< the second thread's first particle (advance_share)
  std::vector<std::uint32_t> particles;  ///< the staged particles, increasing; slot s holds particles[s]
  std::vector<std::uint32_t> slot;       ///< per particle from `first` on: its slot (staged ones only)
  std::vector<Vec3> force, torque;       ///< per particle from `first` on: the first thread's sums
  std::vector<StagedSlot> mail;          ///< per slot: the sums handed over
  /// Per block of the first thread: the slots whose last row is in it (handed over after it).
  std::vector<std::vector<std::uint32_t>> hand_over_after;
  /// Per block of the second thread (from its first): the slots of the sums it continues,
  /// whose first row of its own is in that block (taken over before it).
  std::vector<std::vector<std::uint32_t>> take_over_before;
};

/// Scratch of the contact pass kept between steps, and which resultants the pass summed.
struct ForceWorkspace {
  /// Per particle, after a pass: 1 when particles.force/torque already hold the row-order sum
  /// of its contacts, 0 when the integrator must complete it from the rows (a particle whose
  /// rows fall to two threads, unless the second continues the first's sum: see
  /// wait_for_first; on two threads also a particle of the second thread's share whose rows
  /// are all the first's, completed with nothing to add, so that it starts from the sum the
  /// first thread stages: StagedSums). Empty when every particle was summed (one thread).
  std::vector<std::uint8_t> summed;
  /// Per particle, bit t set when thread t adds its rows into particles.force/torque. For a
  /// particle left to the integrator, that is the thread of its first rows: it sums their
  /// prefix of the row-order sum, and the integrator adds the rest, from gather_from on.
  std::vector<std::uint8_t> adders;
  /// Per particle left to the integrator (summed 0): the first entry of the gather index
  /// (PairTable::entry) that the pass did not add.
  std::vector<std::uint32_t> gather_from;
  /// The particles left to the integrator (summed 0), in increasing order: a few hundred of
  /// 10,000 on two threads, which the integrator visits without reading every `summed`.
  std::vector<std::uint32_t> unsummed;
  // Per thread: the rows of the current block that need the law, their branch vectors, and
  // the rows whose contact was lost in the pre-pass.
  std::vector<std::vector<std::uint32_t>> active_rows, lost_rows;
  std::vector<std::vector<double>> branch;  ///< x, y, z of each row, kReductionBlock + 8 apart
  std::vector<int> block_owner;  ///< thread of each reduction block (threaded pass)
  /// Per reduction block (threaded pass): the particles its rows read that a later thread
  /// advances (advance_share). Their lines are in that thread's cache; the pass loads them in a
  /// loop of their own before the block's rows, which keeps several times more of those misses
  /// in flight than the law's gathers do (forces.cpp, read_remote). Derived from the rows'
  /// identity and the team, like `summed`.
  std::vector<std::vector<std::uint32_t>> remote;
  /// Two threads: per particle block (kParticleBlock), the last of the first thread's blocks
  /// whose rows read or add to one of its particles (−1: none). Once the first thread is past
  /// it, the second may advance that block (AdvanceTeam::run_early). Derived with the marks.
  std::vector<int> last_reader;
  /// Two threads: per block of the second thread, how many of the first thread's blocks must be
  /// done before it starts (its particles continue sums the first thread began; 0: none).
  std::vector<int> wait_for_first;
  std::vector<std::vector<int>> wait_scratch;  ///< per thread, the same before they are merged
  /// Per thread, on a pass that keeps the marks: the runs [first, last) of the particles it
  /// advances (advance_share) whose resultants it zeroes before its rows, those that an earlier
  /// thread adds to first (`cross_zero`), the rest after (`own_zero`). A thread adds only to
  /// particles of its own share and of the threads after it, so each thread publishes that its
  /// cross runs are zeroed and the threads wait for it only before their rows, instead of a
  /// barrier after all the zeroing.
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> cross_zero, own_zero;
  /// What `summed`, `unsummed`, `wait_for_first` and the zero runs were derived from: they depend only on the
  /// rows' identity (PairTable::gather_version) and the team size, so they are kept between
  /// rebuilds.
  std::uint64_t marks_version = 0;
  int marks_threads = 0;
  /// s, per thread of the last pass: the time it spent on its rows (wall clock), for the
  /// benchmark's view of how evenly the team's threads ran (bench_step --thread-times 1).
  std::vector<double> rows_seconds;
  StateMirror mirror;  ///< two threads apart: the first thread's copy of the particles' state
  StagedSums staged;   ///< two threads apart: the first thread's sums for the second's particles
};

/// `adhesion_on`: contacts that form now are adhesive (eq. 6-8 during compaction).
/// `threaded`: run the rows on the OpenMP team (the result is the same either way).
/// Writes the per-row results only; the integrator gathers them.
ForcePassResult compute_contact_forces(const ContactModel& model, bool adhesion_on,
                                       const Particles& particles, const PeriodicCell& cell,
                                       double dt, PairTable& pairs, bool threaded = true);

/// The same pass, which also leaves each particle's resultant force and torque in
/// particles.force / particles.torque (bit-identical to the gather) wherever
/// `workspace.summed` says so; pass the workspace on to integrate_particles().
ForcePassResult compute_contact_forces(const ContactModel& model, bool adhesion_on,
                                       Particles& particles, const PeriodicCell& cell, double dt,
                                       PairTable& pairs, bool threaded, ForceWorkspace& workspace);

/// The same pass in parts, so that a caller can run it on a team with other work
/// (Simulation::step runs it and the integrator, AdvanceTeam, in one run of its WorkerTeam,
/// with a barrier between them instead of a join and a fork). Construct it before the run,
/// call run() on every thread of a team `if (team())` (a WorkerTeam run or an OpenMP region:
/// the pass's own barriers are TeamBarriers), or once without one, then result() on any thread
/// and finish() once after the run. compute_contact_forces(..., workspace) is exactly that, on
/// an OpenMP region.
class ContactPassTeam {
 public:
  ContactPassTeam(const ContactModel& model, bool adhesion_on, Particles& particles, const PeriodicCell& cell,
                  double dt, PairTable& pairs, bool threaded, ForceWorkspace& workspace);
  ContactPassTeam(const ContactPassTeam&) = delete;
  ContactPassTeam& operator=(const ContactPassTeam&) = delete;
  bool team() const { return team_; }
  /// Two threads: how many of its blocks (team_share) the first thread has done in this pass
  /// (release).
  const std::atomic<int>& first_blocks_done() const { return first_done_; }
  /// Thread t of the nt of the team; with team() false thread 0 runs every row and the
  /// others return.
  void run(int t, int nt);
  ForcePassResult result() const;  ///< after every thread's run: the blocks' sums, in block order
  void finish();                   ///< after the run, once: what the workspace's marks hold for

 private:
  const ContactModel& model_;
  bool adhesion_on_;
  Particles& particles_;
  const PeriodicCell& cell_;
  double dt_;
  PairTable& pairs_;
  ForceWorkspace& ws_;
  std::vector<ForcePassResult> partial_;  ///< per reduction block
  bool team_ = false;
  int team_size_ = 1;        ///< threads the workspace is set up for
  bool marks_kept_ = false;  ///< the workspace's marks hold for the rows and the team
  TeamBarrier barrier_;               ///< the pass's barriers (when the marks are recomputed)
  std::atomic<int> first_done_{0};    ///< two threads: blocks the first thread has done
  std::atomic<int> cross_zeroed_{0};  ///< threads 1, 2, ... that have zeroed their cross_zero runs
};

/// Rows are reduced in blocks of this size, blocks in order: the result is the same for
/// every thread count.
inline constexpr std::size_t kReductionBlock = 2048;
/// Particles per block of the integrator's reductions.
inline constexpr std::size_t kParticleBlock = 512;

/// Thread t's share [first, last) of `blocks` blocks on a team of nt: contiguous runs, in
/// thread order, so that most particles have all their rows (spatially sorted, neighbours have
/// close indices) on one thread. The contact pass splits its reduction blocks by it.
inline std::pair<std::size_t, std::size_t> team_share(std::size_t blocks, int nt, int t) {
  const std::size_t u = static_cast<std::size_t>(t), threads = static_cast<std::size_t>(nt);
  return {blocks * u / threads, blocks * (u + 1) / threads};
}

/// Thread t's particles [first, last) of n on a team of nt, for the integrator (and the pass's
/// zeroing of the resultants): from the first i of the thread's rows (its team_share of the
/// reduction blocks), rounded down to a multiple of 8, the integrator's lanes, to the next
/// thread's. Rows are sorted by (i, j) with i < j, so a particle before that point has all its
/// rows on the threads before: no thread's integrator reads rows another thread writes. (Split
/// at the middle particle block instead, the first thread advanced the first particles of the
/// second thread's rows and read those rows' results, and the second thread's first reduction
/// block then took 37.5 µs instead of 21.7, its stores waiting on those lines: two threads,
/// N = 10,000, far placement; issue 12, session 13.) The split depends only on the rows and
/// the team, and changes no result (integrator.cpp).
std::pair<std::size_t, std::size_t> advance_share(const PairTable& pairs, std::size_t n, int nt, int t);

}  // namespace grainfit
