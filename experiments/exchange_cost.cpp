// exchange_cost: what the boundary of a two-thread step costs on the two CPUs given, with the
// boundary's particles shared in place (as the contact pass does now), through a packed mailbox,
// or read in order, each against the same work done by one thread on one CPU.
//   taskset -c 0,1 exchange_cost [--steps 3000] [--rounds 3] [--middle 343] [--wrap 470]
//                                [--visits 1.6]
//
// A model of one step's traffic between the two threads of bench_step at N = 10,000 (issue 12;
// experiments/speed_history.md, sessions 12-18): the first thread's rows read the centres,
// velocities and spins of the particles that the second thread advances (--middle of them just
// past the split, --wrap at the end of the numbering, 813 in all in bench_step's packing), each
// --visits times on average, and begin their resultants, which the second thread's integrator
// reads. Nothing else runs, so a way's extra time on two CPUs is what its exchange costs on the
// critical path:
//   the first thread:  read x, v, w of the shared particles in a gather order (shuffled within
//                      windows of 32, the wrap first); add a force and a torque to their
//                      resultants;
//   the second thread: read the resultants; advance x, v, w; zero the resultants.
// Ways:
//   in_place        the particles' own arrays (Vec3, array of structures), as the pass now;
//   mailbox         the second thread also writes a packed copy of x, v, w past the cache
//                   (non-temporal stores), which the first thread copies in order into a private
//                   ghost array before its gathers; the first thread sums into a private array
//                   and writes it, packed, past the cache into a second mailbox that the second
//                   thread reads in order;
//   mailbox_cached  the same with ordinary stores into the mailboxes;
//   pull            in place, but the first thread copies the shared particles' x, v, w in
//                   order into its private array first, and writes its sums back in order.
// Each phase is timed on its own thread between spin barriers, medians over the steps; then
// the same way runs both phases on the first CPU alone. "exchange" is the difference of the
// steps.
#include <immintrin.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "line_transfer.hpp"

namespace {

struct V3 {
  double x, y, z;
};

struct SpinBarrier {
  alignas(64) std::atomic<int> count{0};
  alignas(64) std::atomic<int> generation{0};
  void arrive_and_wait() {
    const int g = generation.load(std::memory_order_acquire);
    if (count.fetch_add(1, std::memory_order_acq_rel) == 1) {
      count.store(0, std::memory_order_relaxed);
      generation.store(g + 1, std::memory_order_release);
    } else {
      while (generation.load(std::memory_order_acquire) == g) _mm_pause();
    }
  }
};

double now_ns() {
  return std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Packed copies, 8 particles x 9 doubles = 9 lines per group, written with or without the cache.
void store_line(double* dst, const double* src, bool past_cache) {
  if (past_cache) {
    for (int k = 0; k < 8; k += 2) _mm_stream_pd(dst + k, _mm_loadu_pd(src + k));
  } else {
    std::memcpy(dst, src, 64);
  }
}

struct Model {
  std::size_t n = 10000;
  std::vector<std::uint32_t> shared;  // particles the first thread reads and begins sums of
  std::vector<std::uint32_t> gather;  // the first thread's visits to them (with repeats), row order
  std::vector<V3> x, v, w, F, T;
  // The mailboxes, on whole lines: 9 doubles per shared particle (x, v, w), and 8 (F, T, 2 unused).
  std::unique_ptr<double, decltype(&std::free)> state_box{nullptr, &std::free}, sums_box{nullptr, &std::free};
  double* box_state = nullptr;
  double* box_sums = nullptr;
  std::vector<double> ghost_state, ghost_sums;
  std::vector<std::uint32_t> gather_slot;  // the gather in slots of `shared`
};

Model make_model(std::size_t n, std::size_t middle, std::size_t wrap, double visits, unsigned seed) {
  Model m;
  m.n = n;
  const std::size_t half = n / 2 + 72;
  for (std::size_t k = 0; k < middle; ++k) m.shared.push_back(static_cast<std::uint32_t>(half + k));
  for (std::size_t k = 0; k < wrap; ++k) m.shared.push_back(static_cast<std::uint32_t>(n - wrap + k));
  // Rows in (i, j) order: i walks the first thread's particles, j lands on a shared particle
  // near where it should; model it as the shared list in order, each visited ~`visits` times,
  // shuffled within windows of 32 (the j of neighbouring i's).
  std::mt19937 rng(seed);
  std::vector<std::uint32_t> slots;
  for (std::size_t s = 0; s < m.shared.size(); ++s) {
    const int reps = std::poisson_distribution<int>(visits)(rng);
    for (int r = 0; r < std::max(1, reps); ++r) slots.push_back(static_cast<std::uint32_t>(s));
  }
  for (std::size_t a = 0; a < slots.size(); a += 32)
    std::shuffle(slots.begin() + a, slots.begin() + std::min(slots.size(), a + 32), rng);
  // The wrap is read by the first thread's first rows, the middle by its last: wrap first.
  std::stable_partition(slots.begin(), slots.end(), [&](std::uint32_t s) { return s >= middle; });
  m.gather_slot = slots;
  for (std::uint32_t s : slots) m.gather.push_back(m.shared[s]);
  m.x.assign(n, {1, 2, 3});
  m.v.assign(n, {0.1, 0.2, 0.3});
  m.w.assign(n, {0.01, 0.02, 0.03});
  m.F.assign(n, {0, 0, 0});
  m.T.assign(n, {0, 0, 0});
  const std::size_t ns = m.shared.size() + 8;
  const std::size_t state_bytes = ((ns * 9 * 8 + 63) / 64) * 64, sums_bytes = ns * 8 * 8;
  m.state_box.reset(static_cast<double*>(std::aligned_alloc(64, state_bytes)));
  m.sums_box.reset(static_cast<double*>(std::aligned_alloc(64, sums_bytes)));
  m.box_state = m.state_box.get();
  m.box_sums = m.sums_box.get();
  std::memset(m.box_state, 0, state_bytes);
  std::memset(m.box_sums, 0, sums_bytes);
  m.ghost_state.assign(ns * 9, 0.0);
  m.ghost_sums.assign(ns * 8, 0.0);
  return m;
}

enum class Way { in_place, mailbox, mailbox_cached, pull, prefetch_write };

struct Times {
  std::vector<double> a, b, step;
};

double median(std::vector<double> t) {
  std::sort(t.begin(), t.end());
  return t.empty() ? 0 : t[t.size() / 2];
}

// The first thread's gathers from its private copies, and its sums into private slots.
void gather_ghosts(Model& m) {
  for (std::uint32_t sl : m.gather_slot) {
    const double* g = m.ghost_state.data() + 9 * sl;
    double* f = m.ghost_sums.data() + 8 * sl;
    f[0] += g[0] * 1e-3 + g[4]; f[1] += g[1] * 1e-3 + g[5]; f[2] += g[2] * 1e-3 + g[3];
    f[3] += g[6]; f[4] += g[7]; f[5] += g[8];
  }
}

void phase_first(Model& m, Way way) {
  const std::size_t ns = m.shared.size();
  const bool past = way == Way::mailbox;
  if (way == Way::in_place || way == Way::prefetch_write) {
    for (std::uint32_t p : m.gather) {
      // Component by component: copying whole V3s made GCC stage them on the stack, and the
      // loads that straddled those stores stalled (10.5 against 3 us on one CPU).
      const double ax = m.x[p].x, ay = m.x[p].y, az = m.x[p].z;
      const double bx = m.v[p].x, by = m.v[p].y, bz = m.v[p].z;
      const double cx = m.w[p].x, cy = m.w[p].y, cz = m.w[p].z;
      m.F[p].x += ax * 1e-3 + by; m.F[p].y += ay * 1e-3 + bz; m.F[p].z += az * 1e-3 + bx;
      m.T[p].x += cx; m.T[p].y += cy; m.T[p].z += cz;
    }
  } else if (way == Way::pull) {
    for (std::size_t sl = 0; sl < ns; ++sl) {
      const std::uint32_t p = m.shared[sl];
      double* g = m.ghost_state.data() + 9 * sl;
      g[0] = m.x[p].x; g[1] = m.x[p].y; g[2] = m.x[p].z;
      g[3] = m.v[p].x; g[4] = m.v[p].y; g[5] = m.v[p].z;
      g[6] = m.w[p].x; g[7] = m.w[p].y; g[8] = m.w[p].z;
    }
    std::fill(m.ghost_sums.begin(), m.ghost_sums.end(), 0.0);
    gather_ghosts(m);
    for (std::size_t sl = 0; sl < ns; ++sl) {
      const double* f = m.ghost_sums.data() + 8 * sl;
      const std::uint32_t p = m.shared[sl];
      m.F[p] = {f[0], f[1], f[2]};
      m.T[p] = {f[3], f[4], f[5]};
    }
  } else {
    std::memcpy(m.ghost_state.data(), m.box_state, ns * 9 * sizeof(double));
    std::fill(m.ghost_sums.begin(), m.ghost_sums.end(), 0.0);
    gather_ghosts(m);
    for (std::size_t l = 0; l < ns; ++l) store_line(m.box_sums + 8 * l, m.ghost_sums.data() + 8 * l, past);
    if (past) _mm_sfence();
  }
}

void phase_second(Model& m, Way way) {
  const double dt = 1e-6;
  const std::size_t ns = m.shared.size();
  const bool past = way == Way::mailbox;
  if (way == Way::prefetch_write) {
    // Ask for every line the loop below writes, for writing, before it: as many misses in
    // flight as the core allows, instead of the loop's.
    for (const std::vector<V3>* a : {&m.F, &m.T, &m.x, &m.v, &m.w}) {
      for (std::size_t s0 = 0; s0 < ns;) {  // each run of consecutive particles, line by line
        std::size_t s1 = s0 + 1;
        while (s1 < ns && m.shared[s1] == m.shared[s1 - 1] + 1) ++s1;
        const char* q = reinterpret_cast<const char*>(a->data() + m.shared[s0]);
        const char* end = reinterpret_cast<const char*>(a->data() + m.shared[s1 - 1] + 1);
        for (q -= reinterpret_cast<std::uintptr_t>(q) % 64; q < end; q += 64) __builtin_prefetch(q, 1, 3);
        s0 = s1;
      }
    }
  }
  if (way == Way::in_place || way == Way::pull || way == Way::prefetch_write) {
    for (std::uint32_t p : m.shared) {
      V3& f = m.F[p];
      V3& t = m.T[p];
      m.v[p].x += f.x * dt; m.v[p].y += f.y * dt; m.v[p].z += f.z * dt;
      m.x[p].x += m.v[p].x * dt; m.x[p].y += m.v[p].y * dt; m.x[p].z += m.v[p].z * dt;
      m.w[p].x += t.x * dt; m.w[p].y += t.y * dt; m.w[p].z += t.z * dt;
      f = {0, 0, 0};
      t = {0, 0, 0};
    }
  } else {
    alignas(64) double group[72];
    for (std::size_t s0 = 0; s0 < ns; s0 += 8) {
      const std::size_t e = std::min(ns, s0 + 8);
      for (std::size_t s1 = s0; s1 < e; ++s1) {
        const std::uint32_t p = m.shared[s1];
        const double* fs = m.box_sums + 8 * s1;
        m.v[p].x += fs[0] * dt; m.v[p].y += fs[1] * dt; m.v[p].z += fs[2] * dt;
        m.x[p].x += m.v[p].x * dt; m.x[p].y += m.v[p].y * dt; m.x[p].z += m.v[p].z * dt;
        m.w[p].x += fs[3] * dt; m.w[p].y += fs[4] * dt; m.w[p].z += fs[5] * dt;
        double* g = group + 9 * (s1 - s0);
        g[0] = m.x[p].x; g[1] = m.x[p].y; g[2] = m.x[p].z;
        g[3] = m.v[p].x; g[4] = m.v[p].y; g[5] = m.v[p].z;
        g[6] = m.w[p].x; g[7] = m.w[p].y; g[8] = m.w[p].z;
      }
      for (std::size_t l = 0; l < 9; ++l) store_line(m.box_state + 9 * s0 + 8 * l, group + 8 * l, past);
    }
    if (past) _mm_sfence();
  }
}

Times run(Model& m, Way way, bool one_cpu, int cpu_a, int cpu_b, int steps) {
  SpinBarrier bar;
  Times times;
  if (one_cpu) {  // both phases on the first CPU: the same work without a second cache
    grainfit::experiments::pin_this_thread_to(cpu_a);
    for (int s = 0; s < steps; ++s) {
      const double t0 = now_ns();
      phase_first(m, way);
      const double t1 = now_ns();
      phase_second(m, way);
      const double t2 = now_ns();
      times.a.push_back(t1 - t0);
      times.b.push_back(t2 - t1);
      times.step.push_back(t2 - t0);
    }
    return times;
  }
  std::thread second([&] {
    grainfit::experiments::pin_this_thread_to(cpu_b);
    for (int s = 0; s < steps; ++s) {
      bar.arrive_and_wait();  // the first thread's phase is done
      const double t0 = now_ns();
      phase_second(m, way);
      times.b.push_back(now_ns() - t0);
      bar.arrive_and_wait();
    }
  });
  grainfit::experiments::pin_this_thread_to(cpu_a);
  for (int s = 0; s < steps; ++s) {
    const double t0 = now_ns();
    phase_first(m, way);
    times.a.push_back(now_ns() - t0);
    bar.arrive_and_wait();
    bar.arrive_and_wait();  // the second thread's phase
    times.step.push_back(now_ns() - t0);
  }
  second.join();
  return times;
}

}  // namespace

// A count option's value: an integer in [lo, hi], or an error naming the key and the range.
bool parse_count(const std::string& key, const char* text, long lo, long hi, long& out) {
  char* end = nullptr;
  const long n = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || n < lo || n > hi) {
    std::fprintf(stderr, "exchange_cost: %s '%s': want an integer in [%ld, %ld]\n", key.c_str(), text, lo, hi);
    return false;
  }
  out = n;
  return true;
}

int main(int argc, char** argv) {
  long steps = 3000, rounds = 3, middle = 343, wrap = 470;
  double visits = 1.6;
  for (int k = 1; k < argc; k += 2) {
    const std::string key = argv[k];
    if (k + 1 >= argc) {
      std::fprintf(stderr, "exchange_cost: %s needs a value\n", key.c_str());
      return 2;
    }
    const char* val = argv[k + 1];
    bool ok = true;
    if (key == "--steps") ok = parse_count(key, val, 1, 1000000, steps);
    else if (key == "--rounds") ok = parse_count(key, val, 1, 1000, rounds);
    else if (key == "--middle") ok = parse_count(key, val, 0, 2400, middle);
    else if (key == "--wrap") ok = parse_count(key, val, 0, 2400, wrap);
    else if (key == "--visits") {
      char* end = nullptr;
      visits = std::strtod(val, &end);
      if (end == val || *end != '\0' || !(visits >= 0.1 && visits <= 20)) {
        std::fprintf(stderr, "exchange_cost: --visits '%s': want a number in [0.1, 20]\n", val);
        return 2;
      }
    } else {
      std::fprintf(stderr, "exchange_cost: unknown option %s (--steps, --rounds, --middle, --wrap, --visits)\n", key.c_str());
      return 2;
    }
    if (!ok) return 2;
  }
  if (middle + wrap == 0) {
    std::fprintf(stderr, "exchange_cost: --middle and --wrap are both 0: nothing is shared\n");
    return 2;
  }
  const auto [cpu_a, cpu_b] = grainfit::experiments::first_two_allowed_cpus();
  if (cpu_b < 0) {
    std::fprintf(stderr, "exchange_cost: needs two CPUs (run it under taskset -c A,B)\n");
    return 2;
  }
  Model m = make_model(10000, static_cast<std::size_t>(middle), static_cast<std::size_t>(wrap), visits, 1);
  std::printf("CPUs %d and %d, line transfer %.0f ns; %zu shared particles, %zu visits a step\n", cpu_a, cpu_b,
              grainfit::experiments::median_line_transfer_ns(cpu_a, cpu_b, 100000, 3), m.shared.size(), m.gather.size());
  std::printf("us a step, medians of %ld steps  | two CPUs                   | one CPU                    |\n", steps);
  std::printf("%-15s %8s %8s %8s   %8s %8s %8s   %8s\n", "way", "first", "second", "step", "first", "second", "step",
              "exchange");
  const char* names[] = {"in_place", "mailbox", "mailbox_cached", "pull", "prefetch_write"};
  for (int r = 0; r < rounds; ++r)
    for (int k = 0; k < 5; ++k) {
      const Times two = run(m, static_cast<Way>(k), false, cpu_a, cpu_b, static_cast<int>(steps));
      const Times one = run(m, static_cast<Way>(k), true, cpu_a, cpu_b, static_cast<int>(steps));
      std::printf("%-15s %8.2f %8.2f %8.2f   %8.2f %8.2f %8.2f   %8.2f\n", names[k], median(two.a) * 1e-3,
                  median(two.b) * 1e-3, median(two.step) * 1e-3, median(one.a) * 1e-3, median(one.b) * 1e-3,
                  median(one.step) * 1e-3, (median(two.step) - median(one.step)) * 1e-3);
    }
  return 0;
}
