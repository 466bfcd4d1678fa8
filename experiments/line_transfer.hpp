#pragma once
// How long one cache line takes to move between two CPUs (core_latency, and bench_step's note of
// the placement its threads ran on): two threads, pinned one to each, hand a counter back and
// forth through one atomic on its own cache line; each hand-over is one transfer of that line,
// so half the round trip is the one-way transfer time. Both threads are started here, so the
// caller's own affinity is left as it was.
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>
#include <utility>
#include <vector>

namespace grainfit::experiments {

struct alignas(64) TransferLine {
  std::atomic<long> value{0};
};

inline bool pin_this_thread_to(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0;
}

/// The first two CPUs the calling thread may run on (−1 where there are fewer).
inline std::pair<int, int> first_two_allowed_cpus() {
  int first = -1, second = -1;
  cpu_set_t allowed;
  if (sched_getaffinity(0, sizeof allowed, &allowed) != 0) return {first, second};
  for (int c = 0; c < CPU_SETSIZE && second < 0; ++c)
    if (CPU_ISSET(c, &allowed)) (first < 0 ? first : second) = c;
  return {first, second};
}

/// One repeat: `rounds` round trips between a thread on cpu_a and one on cpu_b. Returns the
/// mean round trip in ns, or a negative value if a thread could not be pinned.
inline double round_trip_ns(int cpu_a, int cpu_b, long rounds) {
  TransferLine line;
  std::atomic<bool> ok{true};
  double seconds = 0;
  std::thread partner([&] {
    if (!pin_this_thread_to(cpu_b)) {
      ok = false;
      line.value.store(-1, std::memory_order_release);
      return;
    }
    for (long k = 0; k < rounds; ++k) {
      long v;
      while ((v = line.value.load(std::memory_order_acquire)) != 2 * k + 1)
        if (v < 0) return;
      line.value.store(2 * k + 2, std::memory_order_release);
    }
  });
  std::thread starter([&] {
    if (!pin_this_thread_to(cpu_a)) {
      ok = false;
      line.value.store(-1, std::memory_order_release);
      return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    for (long k = 0; k < rounds && ok; ++k) {
      line.value.store(2 * k + 1, std::memory_order_release);
      long v;
      while ((v = line.value.load(std::memory_order_acquire)) != 2 * k + 2)
        if (v < 0) break;
    }
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  });
  starter.join();
  partner.join();
  if (!ok) return -1;
  return seconds * 1e9 / static_cast<double>(rounds);
}

/// The median one-way transfer (ns) over `repeats` repeats; negative if a thread could not be pinned.
inline double median_line_transfer_ns(int cpu_a, int cpu_b, long rounds, long repeats) {
  std::vector<double> trips;
  for (long r = 0; r < repeats; ++r) {
    const double t = round_trip_ns(cpu_a, cpu_b, rounds);
    if (t < 0) return -1;
    trips.push_back(t);
  }
  std::sort(trips.begin(), trips.end());
  return trips[trips.size() / 2] / 2;
}

}  // namespace grainfit::experiments
