// Determinism: the same input gives the same trajectory, bit for bit, whatever the thread count.
#include <gtest/gtest.h>
#include <omp.h>

#include <cstring>

#include "grainfit/paths.hpp"
#include "grainfit/servo.hpp"
#include "grainfit/state_hash.hpp"
#include "test_util.hpp"

namespace grainfit {
namespace {

std::uint64_t run(int threads, TeamExchange exchange = TeamExchange::kInPlace) {
  SimulationOptions o;
  o.threads = threads;
  o.min_rows_for_threads = 0;  // the threaded path even for this small system
  o.adaptive_threads = false;   // and always, however fast it is on this machine
  o.team_exchange = exchange;
  // Large enough for several reduction blocks (2048 rows each).
  Simulation sim = testing::prepared_packing(2500, 200e3, testing::table2_model(), 11, 5e-2, o);
  CellServo servo({AxisTarget{AxisControl::kStress, 200e3}, AxisTarget{AxisControl::kStress, 200e3},
                   AxisTarget{AxisControl::kStrainRate, -0.2}}, ServoOptions{});
  for (int k = 0; k < 300; ++k) {
    EXPECT_TRUE(sim.step().ok());
    servo.apply(sim);
  }
  return state_hash(sim);
}

// FNV-1a's published 64-bit test vectors (Fowler, Noll, Vo: "", "a", "foobar"), and the hash
// continued piece by piece equal to the hash of the whole, as report.cpp hashes a file.
TEST(Determinism, Fnv1aMatchesItsReferenceValues) {
  EXPECT_EQ(fnv1a("", 0), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv1a("a", 1), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(fnv1a("foobar", 6), 0x85944171f73967e8ull);
  EXPECT_EQ(fnv1a("bar", 3, fnv1a("foo", 3)), 0x85944171f73967e8ull);
}

// The state hash sees every part of the state it names: one bit of one spin changes it.
TEST(Determinism, TheStateHashSeesOneBitOfOneSpin) {
  Simulation sim = testing::prepared_packing(100, 200e3, testing::table2_model(), 3, 5e-2);
  const std::uint64_t before = state_hash(sim);
  EXPECT_EQ(state_hash(sim), before);
  Vec3& w = sim.mutable_particles().angular_velocity.back();
  std::uint64_t bits;
  std::memcpy(&bits, &w.z, sizeof bits);
  bits ^= 1;
  std::memcpy(&w.z, &bits, sizeof bits);
  EXPECT_NE(state_hash(sim), before);
}

TEST(Determinism, SameHashForOneAndTwoThreadsAndRepeatedRuns) {
  // Several blocks of rows and particles, so that threads really share the work.
  {
    Simulation probe = testing::prepared_packing(2500, 200e3, testing::table2_model(), 11, 5e-2);
    ASSERT_GE(probe.pairs().size(), 3 * kReductionBlock);
  }
  const std::uint64_t one = run(1);
  EXPECT_EQ(one, run(1));
  EXPECT_EQ(one, run(2));
  EXPECT_EQ(one, run(3));
  EXPECT_EQ(one, run(2, TeamExchange::kMirror));  // the first thread reads its own copy
  EXPECT_EQ(one, run(3, TeamExchange::kMirror));  // (two threads only: in place on three)
}

// The first thread's copy of the state (StateMirror) stays current whatever happens between
// its steps: steps in the other modes (here the probe switches among one thread, in place and
// the copy every 8 steps, in whatever order the timings give), list rebuilds, changes made
// from outside (mutable_particles, stop_motion), and a copy of the simulation. Each would leave a stale copy if it were not
// refreshed, and the hash would differ from one thread's.
TEST(Determinism, TheFirstThreadsCopyOfTheStateStaysCurrent) {
  const auto history = [](int threads, TeamExchange exchange, bool adaptive, std::size_t* rebuilds) {
    SimulationOptions o;
    o.threads = threads;
    o.min_rows_for_threads = 0;
    o.adaptive_threads = adaptive;
    o.thread_probe_interval = 8;
    o.team_exchange = exchange;
    Simulation sim = testing::prepared_packing(2500, 200e3, testing::table2_model(), 11, 5e-2, o);
    const std::size_t rebuilds_before = sim.rebuild_count();
    const std::uint64_t mirrored_before = sim.mirrored_steps();
    // Fast enough to move the particles past the skin, hence rebuild the list, within the run.
    CellServo servo({AxisTarget{AxisControl::kStress, 200e3}, AxisTarget{AxisControl::kStress, 200e3},
                     AxisTarget{AxisControl::kStrainRate, -20.0}}, ServoOptions{});
    for (int k = 0; k < 300; ++k) {
      if (k == 100)
        for (Vec3& v : sim.mutable_particles().velocity) v = 0.5 * v;
      if (k == 150) {  // a copy starts without the first thread's copy of the state (StateMirror)
        Simulation copy = sim;
        sim = copy;
      }
      if (k == 200) sim.stop_motion();
      EXPECT_TRUE(sim.step().ok());
      servo.apply(sim);
    }
    if (rebuilds) *rebuilds = sim.rebuild_count() - rebuilds_before;
    return std::pair{state_hash(sim), sim.mirrored_steps() - mirrored_before};
  };
  std::size_t rebuilds = 0;
  const auto one = history(1, TeamExchange::kAutomatic, true, nullptr);
  const auto mirror = history(2, TeamExchange::kMirror, false, &rebuilds);
  EXPECT_GE(rebuilds, 1u);  // so that a rebuild's refresh is exercised
  EXPECT_EQ(mirror.second, 300u);
  EXPECT_EQ(one.first, mirror.first);
  const auto probed = history(2, TeamExchange::kAutomatic, true, nullptr);
  EXPECT_GT(probed.second, 0u);  // every probe runs some steps with the copy
  EXPECT_EQ(one.first, probed.first);
}

// An exchange that is none of the three is refused, naming the key and the allowed values.
TEST(Determinism, AnUnknownTeamExchangeIsRefused) {
  SimulationOptions o;
  o.team_exchange = static_cast<TeamExchange>(7);
  const Status s = o.validate();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("team_exchange"), std::string::npos) << s.message();
  o.team_exchange = TeamExchange::kMirror;
  EXPECT_TRUE(o.validate().ok());
}

// set_options with only the threading mode changed leaves the trajectory as it was; a new
// dt_safety takes effect at once.
TEST(Determinism, SetOptionsWithOnlyTheThreadingChangedKeepsTheTrajectory) {
  const auto steps = [](Simulation& sim, int n) {
    CellServo servo({AxisTarget{AxisControl::kStress, 200e3}, AxisTarget{AxisControl::kStress, 200e3},
                     AxisTarget{AxisControl::kStrainRate, -0.2}}, ServoOptions{});
    for (int k = 0; k < n; ++k) {
      EXPECT_TRUE(sim.step().ok());
      servo.apply(sim);
    }
  };
  Simulation base = testing::prepared_packing(400, 200e3, testing::table2_model(), 13, 5e-2);
  steps(base, 30);  // mid-way between two time-step refreshes (every 50 steps)
  Simulation plain = base, reset = base, faster = base;
  SimulationOptions o = base.options();
  o.adaptive_threads = !o.adaptive_threads;
  o.min_rows_for_threads = 0;
  ASSERT_TRUE(reset.set_options(o).ok());
  EXPECT_EQ(reset.dt(), plain.dt());
  steps(plain, 100);
  steps(reset, 100);
  EXPECT_EQ(state_hash(plain), state_hash(reset));

  SimulationOptions f = base.options();
  f.dt_safety = 0.5 * base.options().dt_safety;
  ASSERT_TRUE(faster.set_options(f).ok());
  EXPECT_LT(faster.dt(), 0.6 * base.dt());
}

// The recorded history of a drained path (every column but wall time), hashed.
std::uint64_t history_hash(int threads) {
  SimulationOptions o;
  o.threads = threads;
  o.min_rows_for_threads = 0;
  o.adaptive_threads = false;
  Simulation sim = testing::prepared_packing(2500, 200e3, testing::table2_model(), 12, 5e-2, o);
  PathOptions p;
  p.Pc_Pa = 200e3;
  p.inertia_number = 1e-2;
  p.eps_a_max = 0.004;
  p.record_every_eps = 2e-4;
  auto r = run_path(sim, p);
  EXPECT_TRUE(r.ok()) << r.status().message();
  std::uint64_t h = kFnv1aOffset;
  for (const HistoryRow& row : r.value().history) {  // field by field: no padding bytes hashed
    const double v[] = {row.eps_a, row.eps_v, row.q_Pa, row.p_Pa, row.sigma1_Pa, row.sigma3_Pa, row.porosity,
                        row.coordination, row.mechanical_coordination, row.unbalanced_force, row.inertia_number,
                        row.time_s, static_cast<double>(row.step), static_cast<double>(row.stage)};
    h = fnv1a(v, sizeof v, h);
  }
  EXPECT_GT(r.value().history.size(), 10u);
  return h;
}

TEST(Determinism, DrainedHistoryIsBitIdenticalOnOneAndTwoThreads) {
  const std::uint64_t one = history_hash(1);
  EXPECT_EQ(one, history_hash(2));
}

}  // namespace
}  // namespace grainfit
