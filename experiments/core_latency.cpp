// How long one cache line takes to move between two CPUs: two threads, pinned one to each,
// hand a counter back and forth through one atomic on its own cache line; each hand-over
// is one transfer of that line, so half the round trip is the one-way transfer time.
//   core_latency [--cpus 0,1] [--rounds 200000] [--repeats 5]
// Prints each repeat's round trip and the median one-way time (ns). On one chip's cores
// (a shared L3) this is some tens of ns; between sockets, or between the vCPUs of a virtual
// machine placed on different sockets, a few hundred. It bounds what a threaded step can
// gain: every line that one thread writes and the other then reads (the particles near the
// threads' boundary, the rows the integrator gathers) costs a transfer every step
// (README, "Threads").
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

namespace {

struct alignas(64) Line {
  std::atomic<long> value{0};
};

bool pin_to(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0;
}

// One repeat: `rounds` round trips between the calling thread (on cpu_a) and a partner (on
// cpu_b). Returns the mean round trip in ns, or a negative value if a thread could not be pinned.
double round_trip_ns(int cpu_a, int cpu_b, long rounds) {
  Line line;
  std::atomic<bool> partner_ok{true};
  std::thread partner([&] {
    if (!pin_to(cpu_b)) {
      partner_ok = false;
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
  if (!pin_to(cpu_a)) {
    line.value.store(-1, std::memory_order_release);
    partner.join();
    return -1;
  }
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < rounds && partner_ok; ++k) {
    line.value.store(2 * k + 1, std::memory_order_release);
    long v;
    while ((v = line.value.load(std::memory_order_acquire)) != 2 * k + 2)
      if (v < 0) break;
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  partner.join();
  if (!partner_ok) return -1;
  return s * 1e9 / static_cast<double>(rounds);
}

}  // namespace

int main(int argc, char** argv) {
  int cpu_a = 0, cpu_b = 1;
  long rounds = 200000, repeats = 5;
  for (int a = 1; a < argc; a += 2) {
    const std::string k = argv[a];
    if (a + 1 >= argc) {
      std::fprintf(stderr, "core_latency: %s needs a value\n", k.c_str());
      return 2;
    }
    const char* v = argv[a + 1];
    if (k == "--cpus") {
      if (std::sscanf(v, "%d,%d", &cpu_a, &cpu_b) != 2 || cpu_a < 0 || cpu_b < 0 || cpu_a == cpu_b) {
        std::fprintf(stderr, "core_latency: --cpus '%s': want two different CPU numbers, e.g. 0,1\n", v);
        return 2;
      }
    } else if (k == "--rounds" || k == "--repeats") {
      char* end = nullptr;
      const long n = std::strtol(v, &end, 10);
      if (*end != '\0' || n < 1 || n > 100000000) {
        std::fprintf(stderr, "core_latency: %s '%s': want an integer in [1, 1e8]\n", k.c_str(), v);
        return 2;
      }
      (k == "--rounds" ? rounds : repeats) = n;
    } else {
      std::fprintf(stderr, "core_latency: unknown option %s (--cpus A,B --rounds N --repeats N)\n", k.c_str());
      return 2;
    }
  }
  std::vector<double> trips;
  for (long r = 0; r < repeats; ++r) {
    const double t = round_trip_ns(cpu_a, cpu_b, rounds);
    if (t < 0) {
      std::fprintf(stderr, "core_latency: cannot pin threads to CPUs %d and %d\n", cpu_a, cpu_b);
      return 1;
    }
    std::printf("repeat %ld: round trip %.1f ns\n", r + 1, t);
    trips.push_back(t);
  }
  std::sort(trips.begin(), trips.end());
  const double median = trips[trips.size() / 2];
  std::printf("CPUs %d and %d: median round trip %.1f ns, one-way line transfer %.1f ns (%ld rounds x %ld)\n", cpu_a,
              cpu_b, median, median / 2, rounds, repeats);
  return 0;
}
