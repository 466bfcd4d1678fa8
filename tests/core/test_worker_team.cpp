// The simulation's persistent team (worker_team.hpp): every member runs each body once, what the
// members wrote is visible to the caller when run() returns, its barrier orders phases however
// often it is used, sleeping workers wake for the next run, and the waits spin or yield as
// core/src/spin_wait.hpp says.
#include <gtest/gtest.h>
#include <omp.h>

#include <sched.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <thread>
#include <utility>
#include <vector>

#include "../../core/src/spin_wait.hpp"  // the waits' policy (private to the core)
#include "../../experiments/line_transfer.hpp"  // first_two_allowed_cpus, pin_this_thread_to
#include "grainfit/team_barrier.hpp"
#include "grainfit/worker_team.hpp"
#include "test_util.hpp"

namespace grainfit {
namespace {

TEST(WorkerTeam, EveryMemberRunsEachBodyOnceAndItsWritesAreVisible) {
  for (int size : {1, 2, 3}) {
    WorkerTeam team(size);
    ASSERT_EQ(team.size(), size);
    std::vector<long> runs(static_cast<std::size_t>(size), 0);
    std::vector<int> seen_size(static_cast<std::size_t>(size), 0);
    for (int k = 0; k < 2000; ++k) {
      auto body = [&](int t, int nt) {
        ++runs[static_cast<std::size_t>(t)];  // plain writes: run() must publish them
        seen_size[static_cast<std::size_t>(t)] = nt;
      };
      team.run(body);
      for (int t = 0; t < size; ++t) ASSERT_EQ(runs[static_cast<std::size_t>(t)], k + 1) << "member " << t << ", run " << k;
    }
    for (int t = 0; t < size; ++t) EXPECT_EQ(seen_size[static_cast<std::size_t>(t)], size);
  }
}

TEST(WorkerTeam, ItsBarrierOrdersPhasesEveryTime) {
  const int size = 3;
  WorkerTeam team(size);
  TeamBarrier barrier;
  std::vector<long> slot(size, 0);
  long mismatches = 0;
  for (int k = 1; k <= 300; ++k) {
    std::vector<long> sums(size, 0);
    auto body = [&](int t, int nt) {
      for (int phase = 0; phase < 4; ++phase) {
        slot[static_cast<std::size_t>(t)] = 1000L * k + phase;
        barrier.arrive_and_wait(nt);  // every member's write of this phase is visible after it
        long s = 0;
        for (int u = 0; u < nt; ++u) s += slot[static_cast<std::size_t>(u)];
        sums[static_cast<std::size_t>(t)] += s == nt * (1000L * k + phase) ? 0 : 1;
        barrier.arrive_and_wait(nt);  // nobody writes the next phase before all have read
      }
    };
    team.run(body);
    for (const long s : sums) mismatches += s;
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(WorkerTeam, SleepingWorkersWakeForTheNextRun) {
  WorkerTeam team(2);
  long total = 0;
  auto body = [&](int t, int) {
    if (t == 1) ++total;
  };
  for (int k = 0; k < 5; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(3));  // past the spin: the worker sleeps
    team.run(body);
  }
  EXPECT_EQ(total, 5);
}

// A simulation's team steps on its persistent team; a copy starts its own (the two step at the
// same time here), and both give the bits of one thread.
TEST(WorkerTeam, ASimulationAndItsCopyStepOnTheirOwnTeams) {
  Simulation sim = testing::prepared_packing(1500, 200e3, testing::table2_model(), 7, 5e-2);
  SimulationOptions o = sim.options();
  o.threads = 2;
  o.adaptive_threads = false;
  o.min_rows_for_threads = 0;
  ASSERT_TRUE(sim.set_options(o).ok());
  sim.set_velocity_gradient({0.05, 0.05, -0.1});
  Simulation one = sim;
  SimulationOptions o1 = o;
  o1.threads = 1;
  ASSERT_TRUE(one.set_options(o1).ok());
  Simulation copy = sim;
  const std::uint64_t before = sim.threaded_steps();
  // The two at once, from two threads: a shared team would mix their runs.
  bool copy_ok = false;
  std::thread other([&] { copy_ok = copy.run(300).ok(); });
  ASSERT_TRUE(sim.run(300).ok());
  other.join();
  ASSERT_TRUE(copy_ok);
  ASSERT_TRUE(one.run(300).ok());
  EXPECT_EQ(sim.threaded_steps() - before, 300u);
  EXPECT_EQ(copy.threaded_steps() - before, 300u);
  EXPECT_EQ(one.threaded_steps() - before, 0u);
  for (std::size_t k = 0; k < sim.particles().size(); ++k) {
    ASSERT_EQ(std::memcmp(&sim.particles().position[k], &one.particles().position[k], sizeof(Vec3)), 0) << "particle " << k;
    ASSERT_EQ(std::memcmp(&copy.particles().position[k], &one.particles().position[k], sizeof(Vec3)), 0) << "particle " << k;
  }
  omp_set_num_threads(1);
}

using experiments::first_two_allowed_cpus;
using experiments::pin_this_thread_to;

// Waits yield (a system call, which empties the TLB here) only past kSpinBeforeYield where the
// thread has a CPU of its own, and after a few spins elsewhere (spin_wait.hpp).
namespace {
struct TimedWait {
  double seconds;
  std::uint64_t yields;
};
void busy_for(std::chrono::microseconds d) {
  const auto until = std::chrono::steady_clock::now() + d;
  while (std::chrono::steady_clock::now() < until) {
  }
}
bool shorter_than_the_spin(double seconds) {
  return seconds < 0.5 * std::chrono::duration<double>(kSpinBeforeYield).count();
}
// Waits for a flag another thread sets `delay` of busy work after this thread starts waiting,
// on CPU `setter_cpu` if it is not negative.
TimedWait wait_for_flag(std::chrono::microseconds delay, int setter_cpu = -1) {
  std::atomic<int> ready{0}, go{0}, flag{0};
  std::thread setter([&] {
    if (setter_cpu >= 0) pin_this_thread_to(setter_cpu);
    ready.store(1, std::memory_order_release);
    while (go.load(std::memory_order_acquire) == 0) std::this_thread::yield();
    busy_for(delay);
    flag.store(1, std::memory_order_release);
  });
  while (ready.load(std::memory_order_acquire) == 0) std::this_thread::yield();  // the setter is on its CPU
  const std::uint64_t before = spin_detail::yields;
  const auto t0 = std::chrono::steady_clock::now();
  go.store(1, std::memory_order_release);
  spin_until_at_least(flag, 1);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::uint64_t yields = spin_detail::yields - before;
  setter.join();
  return {s, yields};
}
// The first of a few waits of 2 ms that lasted at least 1 ms (this thread may be descheduled
// between its go and its wait, and the setter be done by then).
TimedWait long_wait() {
  TimedWait w{0, 0};
  for (int k = 0; k < 20 && w.seconds < 1e-3; ++k) w = wait_for_flag(std::chrono::microseconds(2000));
  return w;
}
}  // namespace

TEST(SpinWait, YieldsAfterAFewSpinsUnlessTheThreadHasACpuOfItsOwn) {
  ASSERT_FALSE(spin_detail::own_cpu);  // the default: an OpenMP region's threads
  const TimedWait shared = long_wait();
  ASSERT_GE(shared.seconds, 1e-3);
  EXPECT_GT(shared.yields, 0u);
  {
    OwnCpuScope own(true);
    EXPECT_TRUE(spin_detail::own_cpu);
    {
      OwnCpuScope inner(false);
      EXPECT_FALSE(spin_detail::own_cpu);
    }
    EXPECT_TRUE(spin_detail::own_cpu);  // restored
    // A wait past the spin yields: a thread that was to run on this CPU is not held back for long.
    const TimedWait past = long_wait();
    ASSERT_GE(past.seconds, 1e-3);
    EXPECT_GT(past.yields, 0u);
    // A wait shorter than the spin makes no system call. (A wait that happened to last longer,
    // the setter not scheduled in time, proves nothing and is not counted. Where there are two
    // CPUs, the waiter and the setter are on one each: a new thread may start on the waiter's.)
    cpu_set_t all;
    ASSERT_EQ(sched_getaffinity(0, sizeof(all), &all), 0);
    const auto [first, second] = first_two_allowed_cpus();
    if (second >= 0) {
      ASSERT_TRUE(pin_this_thread_to(first));
    }
    int short_waits = 0;
    for (int k = 0; k < 50; ++k) {
      const TimedWait w = wait_for_flag(std::chrono::microseconds(20), second);
      if (!shorter_than_the_spin(w.seconds)) continue;
      ++short_waits;
      EXPECT_EQ(w.yields, 0u) << "a wait of " << w.seconds * 1e6 << " us yielded";
    }
    ASSERT_EQ(sched_setaffinity(0, sizeof(all), &all), 0);
    if (short_waits == 0) GTEST_SKIP() << "no wait was shorter than the spin (a loaded machine)";
  }
  EXPECT_FALSE(spin_detail::own_cpu);
}

// A WorkerTeam whose members have CPUs of their own spins in the run's waits: the caller's wait
// for a worker that is 20 µs behind makes no system call. (The two are pinned apart: the
// scheduler may keep a new worker on the caller's CPU for a while, where the caller yields;
// the first two runs, before the worker has moved and reported it, are not counted.)
TEST(WorkerTeam, MembersWithCpusOfTheirOwnSpinInTheirWaits) {
  cpu_set_t all;
  ASSERT_EQ(sched_getaffinity(0, sizeof(all), &all), 0);
  if (CPU_COUNT(&all) < 2) GTEST_SKIP() << "one CPU: the team's members share it and yield";
  const auto [first, second] = first_two_allowed_cpus();
  WorkerTeam team(2);  // made on all the CPUs: the team spins (no more members than CPUs)
  ASSERT_TRUE(pin_this_thread_to(first));
  int short_waits = 0;
  for (int k = 0; k < 50; ++k) {
    OneShotBarrier done;
    std::uint64_t yields = 0;
    double seconds = 0;
    auto body = [&](int t, int nt) {
      if (t == 1) {
        if (k == 0) pin_this_thread_to(second);
        busy_for(std::chrono::microseconds(20));
        done.arrive_and_wait(nt);
        return;
      }
      const std::uint64_t before = spin_detail::yields;
      const auto t0 = std::chrono::steady_clock::now();
      done.arrive_and_wait(nt);
      seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      yields = spin_detail::yields - before;
    };
    team.run(body);
    if (k < 2 || !shorter_than_the_spin(seconds)) continue;
    ++short_waits;
    EXPECT_EQ(yields, 0u) << "the caller's wait of " << seconds * 1e6 << " us yielded";
  }
  ASSERT_EQ(sched_setaffinity(0, sizeof(all), &all), 0);
  EXPECT_FALSE(spin_detail::own_cpu);  // the run's scope ended with it
  if (short_waits == 0) GTEST_SKIP() << "no wait was shorter than the spin (a loaded machine)";
}

}  // namespace
}  // namespace grainfit
