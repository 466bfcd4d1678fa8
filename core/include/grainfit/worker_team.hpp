#pragma once
// Persistent threads for one simulation's parallel phases (the step, the list rebuild, eq. 20's
// time step), in place of an OpenMP region per phase. Opening a region costs libgomp a
// futex_wake, a system call, on its way in and again at its closing barrier; this machine
// isolates the kernel's page tables without PCID, so a system call also empties that core's
// TLB (one more a step on two threads made the second thread's rows 2–5 µs slower). Here the
// caller is member 0 and dispatches with one store; the other members spin on it between
// phases and sleep only when none comes for a while, or at once where they would hold back
// another member (more members than CPUs, or one on the caller's CPU), so a step of a run
// makes no system call. Its members' waits inside a run spin too where every member has a CPU
// of its own (OwnCpuScope, core/src/spin_wait.hpp), instead of yielding after a few spins.
// Measured (issue 12, session 15; N = 10,000 unless said): two threads,
// the first reaches its rows 1.0–1.5 µs after the step begins instead of 3.1–3.6 µs; three
// threads on two cores, 37.9 → 33.3 ns per particle-step at N = 2,000 and 30.9 → 29.0 ns;
// two threads on one core, 44.2 → 41.0 ns at N = 2,000.
#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

namespace grainfit {

class WorkerTeam {
 public:
  /// A team of `threads` ≥ 1 members: the caller and threads − 1 workers, started here.
  explicit WorkerTeam(int threads);
  ~WorkerTeam();
  WorkerTeam(const WorkerTeam&) = delete;
  WorkerTeam& operator=(const WorkerTeam&) = delete;

  int size() const { return size_; }

  /// Runs body(t, size()) on every member, the caller as t = 0, and returns when all are done
  /// (what they wrote is then visible to the caller). Not reentrant: one run at a time, from
  /// one thread.
  template <class Body>
  void run(Body& body) {
    run_erased([](void* b, int t, int nt) { (*static_cast<Body*>(b))(t, nt); }, &body);
  }

 private:
  using Erased = void (*)(void*, int, int);
  void run_erased(Erased fn, void* body);
  void work(int t);

  int size_;
  std::vector<std::thread> threads_;
  Erased fn_ = nullptr;
  void* body_ = nullptr;
  alignas(64) std::atomic<std::uint32_t> generation_{0};  ///< runs dispatched; the workers wait on it
  alignas(64) std::atomic<int> finished_{0};              ///< workers done with the current run
  alignas(64) std::atomic<int> sleepers_{0};              ///< workers blocked in generation_.wait
  std::atomic<int> caller_cpu_{-1};                        ///< the caller's CPU at the last dispatch
  /// Per member (entry 0 unused), the worker's CPU when it began its last run (−1: none yet),
  /// for the caller's waits.
  std::unique_ptr<std::atomic<int>[]> worker_cpu_;
  std::atomic<bool> stop_{false};
  bool spin_ = true;  ///< whether idle workers spin before sleeping (no more members than CPUs)
};

/// A WorkerTeam an object starts when it first needs one, of the size asked (a new one when the
/// size changes). Copies start their own: a copy of a simulation may step on another thread.
class WorkerTeamSlot {
 public:
  WorkerTeamSlot() = default;
  WorkerTeamSlot(const WorkerTeamSlot&) {}
  WorkerTeamSlot& operator=(const WorkerTeamSlot&) { return *this; }
  WorkerTeamSlot(WorkerTeamSlot&&) noexcept = default;
  WorkerTeamSlot& operator=(WorkerTeamSlot&&) noexcept = default;

  WorkerTeam& get(int threads) {
    if (!team_ || team_->size() != threads) team_ = std::make_unique<WorkerTeam>(threads);
    return *team_;
  }

 private:
  std::unique_ptr<WorkerTeam> team_;
};

}  // namespace grainfit
