#pragma once
// The barrier of a team's phases (the contact pass when it derives its marks, the list rebuild,
// eq. 20's bounds), whoever started the threads: an OpenMP region or a WorkerTeam
// (worker_team.hpp), whose runs have no `#pragma omp barrier`. It spins on an acquire load and
// yields after a few spins, as the step's other waits do (core/src/spin_wait.hpp): a team may
// share one core.
#include <atomic>
#include <thread>

namespace grainfit {

/// A barrier for the nt threads of a region (or of a WorkerTeam run), used any number of times:
/// what `#pragma omp barrier` does, whoever started the threads.
class TeamBarrier {
 public:
  void arrive_and_wait(int nt) {
    const int round = round_.load(std::memory_order_acquire);  // before arriving: the last one moves it on
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) == nt - 1) {
      arrived_.store(0, std::memory_order_relaxed);
      round_.fetch_add(1, std::memory_order_release);
      return;
    }
    for (int spins = 0; round_.load(std::memory_order_acquire) == round; ++spins)
      if (spins > 64) std::this_thread::yield();
  }

 private:
  std::atomic<int> arrived_{0};
  std::atomic<int> round_{0};
};

}  // namespace grainfit
