// How long one cache line takes to move between two CPUs: two threads, pinned one to each,
// hand a counter back and forth through one atomic on its own cache line; each hand-over
// is one transfer of that line, so half the round trip is the one-way transfer time.
//   core_latency [--cpus 0,1] [--rounds 200000] [--repeats 5]
// Prints each repeat's round trip and the median one-way time (ns). On one chip's cores
// (a shared L3) this is some tens of ns; between sockets, or between the vCPUs of a virtual
// machine placed on different sockets, a few hundred. It bounds what a threaded step can
// gain: every line that one thread writes and the other then reads (the particles near the
// threads' boundary, the rows the integrator gathers) costs a transfer every step
// (README, "Two threads").
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "line_transfer.hpp"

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
    const double t = grainfit::experiments::round_trip_ns(cpu_a, cpu_b, rounds);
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
