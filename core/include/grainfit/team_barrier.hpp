#pragma once
// The barrier of a team's phases (the contact pass when it derives its marks, the list rebuild,
// eq. 20's bounds), whoever started the threads: an OpenMP region or a WorkerTeam
// (worker_team.hpp), whose runs have no `#pragma omp barrier`. It waits as the step's other
// waits do (core/src/spin_wait.hpp): it spins before it yields only where the thread has a CPU
// of its own, since a team may share one core.
#include <atomic>

namespace grainfit {

/// A barrier for the nt threads of a region (or of a WorkerTeam run), used any number of times:
/// what `#pragma omp barrier` does, whoever started the threads.
class TeamBarrier {
 public:
  /// Spins, then yields, as the step's other waits do (core/src/spin_wait.hpp).
  void arrive_and_wait(int nt);

 private:
  std::atomic<int> arrived_{0};
  std::atomic<int> round_{0};
};

}  // namespace grainfit
