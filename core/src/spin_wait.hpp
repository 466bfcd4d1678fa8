#pragma once
// Waiting for another thread of the team without a system call on the way out. libgomp's
// barrier has its last arriving thread call futex_wake whether or not a thread sleeps, which
// cost that thread 1-2.6 µs of a 230 µs two-thread step here (N = 10,000; issue 12, session 14).
//
// How long a wait spins before it yields depends on whether the thread has a CPU of its own
// (OwnCpuScope). A WorkerTeam with no more members than CPUs says so for its members: they spin
// with `pause` for up to kSpinBeforeYield, since a yield is a system call, and on this machine
// (page tables isolated without PCID) a system call empties the core's TLB. The caller's wait
// for the second thread at the end of a step, yielding every 64 spins, left its next rows 4–6
// µs slower (issue 12, session 16; session 14 had found a 5 µs spin no faster, when every step
// still made libgomp's system calls). Elsewhere (an OpenMP region's threads, a team that shares
// a core: taskset -c 0) a wait yields after a few spins, since spinning there would only hold
// back the thread waited for.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

namespace grainfit {

namespace spin_detail {
inline thread_local bool own_cpu = false;
inline thread_local std::uint64_t yields = 0;  ///< this thread's yields in waits (for the tests)
}  // namespace spin_detail

/// A wait that outlasts this spins, then yields: longer than the waits of a step (the longest,
/// the first thread's for the second's integration in the far placement, ~18 µs at N = 10,000),
/// short next to a time slice (a few ms).
inline constexpr auto kSpinBeforeYield = std::chrono::microseconds(200);

/// For its scope, the calling thread's waits spin before they yield (`own`: it has a CPU of its
/// own) or yield after a few spins (the default).
class OwnCpuScope {
 public:
  explicit OwnCpuScope(bool own) : saved_(spin_detail::own_cpu) { spin_detail::own_cpu = own; }
  ~OwnCpuScope() { spin_detail::own_cpu = saved_; }
  OwnCpuScope(const OwnCpuScope&) = delete;
  OwnCpuScope& operator=(const OwnCpuScope&) = delete;

 private:
  bool saved_;
};

inline void cpu_pause() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

/// Returns once done() holds (done performs the acquire loads). The clock is read only by a
/// wait that outlasts its first 64 spins: most of a step's waits (the second thread's, per
/// block, for the first thread's blocks) are over at once.
template <class Done>
void wait_until(Done&& done) {
  if (spin_detail::own_cpu) {
    std::chrono::steady_clock::time_point start;
    for (bool first = true;; first = false) {
      for (int spins = 0; spins < 64; ++spins) {
        if (done()) return;
        cpu_pause();
      }
      const auto now = std::chrono::steady_clock::now();
      if (first) start = now;
      else if (now - start > kSpinBeforeYield) break;
    }
  }
  for (int spins = 0; !done(); ++spins)
    if (spins > 64) {
      ++spin_detail::yields;
      std::this_thread::yield();
    }
}

/// Returns once `counter` holds at least `target` (acquire: what the threads that counted
/// wrote before their release is visible).
inline void spin_until_at_least(const std::atomic<int>& counter, int target) {
  wait_until([&] { return counter.load(std::memory_order_acquire) >= target; });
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
