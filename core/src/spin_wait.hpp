#pragma once
// Waiting for another thread of the team without a system call on the way out. libgomp's
// barrier has its last arriving thread call futex_wake whether or not a thread sleeps, which
// cost that thread 1-2.6 µs of a 230 µs two-thread step here (N = 10,000; issue 12, session 14).
// The waits below spin on an acquire load and yield after a few spins: a team may share one
// core (taskset -c 0), where spinning would only hold back the thread waited for. (Spinning
// ~5 µs with a pause before yielding was no faster on two cores and slower on one.)
#include <atomic>
#include <thread>

namespace grainfit {

/// Returns once `counter` holds at least `target` (acquire: what the threads that counted
/// wrote before their release is visible).
inline void spin_until_at_least(const std::atomic<int>& counter, int target) {
  for (int spins = 0; counter.load(std::memory_order_acquire) < target; ++spins)
    if (spins > 64) std::this_thread::yield();
}

/// A barrier for one use by the nt threads of a region: each arrives once.
class OneShotBarrier {
 public:
  void arrive_and_wait(int nt) {
    arrive();
    wait(nt);
  }
  /// In two parts, for a thread with work to do between them (AdvanceTeam::run_early).
  void arrive() { arrived_.fetch_add(1, std::memory_order_acq_rel); }
  void wait(int nt) const { spin_until_at_least(arrived_, nt); }
  const std::atomic<int>& arrivals() const { return arrived_; }

 private:
  std::atomic<int> arrived_{0};
};

}  // namespace grainfit
