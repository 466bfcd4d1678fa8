#include "grainfit/team_barrier.hpp"

#include "spin_wait.hpp"

namespace grainfit {

void TeamBarrier::arrive_and_wait(int nt) {
  const int round = round_.load(std::memory_order_acquire);  // before arriving: the last one moves it on
  if (arrived_.fetch_add(1, std::memory_order_acq_rel) == nt - 1) {
    arrived_.store(0, std::memory_order_relaxed);
    round_.fetch_add(1, std::memory_order_release);
    return;
  }
  wait_until([&] { return round_.load(std::memory_order_acquire) != round; });
}

}  // namespace grainfit
