// The simulation's persistent team (worker_team.hpp): every member runs each body once, what the
// members wrote is visible to the caller when run() returns, its barrier orders phases however
// often it is used, and sleeping workers wake for the next run.
#include <gtest/gtest.h>
#include <omp.h>

#include <chrono>
#include <cstring>
#include <thread>
#include <vector>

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

}  // namespace
}  // namespace grainfit
