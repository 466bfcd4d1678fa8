#pragma once
// Runs body(t, nt) on every thread of an OpenMP region when `team`, else once as body(0, 1)
// with no region at all. Even `parallel if (false)` ends in libgomp's barrier, whose futex_wake
// is a system call, and one system call a step (getppid, to measure) cost the step ~1.4 ns per
// particle here: this machine isolates the kernel's page tables without PCID, so a system call
// empties the TLB. One thread, pinned: 33.2 → 32.0 ns at N = 2,000, 36.3 → 34.3 ns at N = 10,000
// (issue 12, session 14).
#include <omp.h>

#include "grainfit/worker_team.hpp"

namespace grainfit {

template <class Body>
void run_on_team(bool team, Body&& body) {
  if (team) {
#pragma omp parallel
    body(omp_get_thread_num(), omp_get_num_threads());
  } else {
    body(0, 1);
  }
}

/// The same on `workers` when given (a simulation's persistent team, worker_team.hpp), else on
/// an OpenMP region. The body's barriers must then be its own (TeamBarrier), not OpenMP's.
template <class Body>
void run_on_team(bool team, WorkerTeam* workers, Body&& body) {
  if (team && workers) workers->run(body);
  else run_on_team(team, body);
}

}  // namespace grainfit
