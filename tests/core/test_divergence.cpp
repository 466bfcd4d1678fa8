// Divergence guards: NaN, runaway velocities and excessive overlaps are caught within a step and
// returned as kDiverged errors that name the likely cause, never a crash or a silent result.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>
#include <limits>

#include "test_util.hpp"

namespace grainfit {
namespace {

Simulation packing() { return testing::prepared_packing(120, 80e3, testing::case2_model(), 4, 5e-2); }

void expect_diverged(Simulation& sim, const char* fragment) {
  Status s;
  int steps = 0;
  for (; steps < 5 && s.ok(); ++steps) s = sim.step();
  ASSERT_FALSE(s.ok()) << "no error after " << steps << " steps";
  EXPECT_LE(steps, 2);
  EXPECT_EQ(s.code(), ErrorCode::kDiverged);
  EXPECT_NE(s.message().find(fragment), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("likely cause"), std::string::npos) << s.message();
}

TEST(Divergence, NonFiniteVelocityIsReported) {
  Simulation sim = packing();
  sim.mutable_particles().velocity[7].y = std::numeric_limits<double>::quiet_NaN();
  expect_diverged(sim, "non-finite");
}

TEST(Divergence, RunawaySpeedIsReported) {
  Simulation sim = packing();
  // A particle crossing a fifth of the smallest radius per step is a blown-up integration.
  sim.mutable_particles().velocity[3].x = 0.5 * sim.particles().min_radius() / sim.dt();
  expect_diverged(sim, "runaway");
}

TEST(Divergence, ExcessiveOverlapIsReported) {
  Simulation sim = packing();
  // Put one sphere almost on top of a neighbour it touches.
  const PairTable& t = sim.pairs();
  std::size_t row = 0;
  while (!(t.flags[row] & kTouching)) ++row;
  Particles& p = sim.mutable_particles();
  const Vec3 target = p.position[t.i[row]];
  const auto im = t.image[row];
  p.position[t.j[row]] = target - Vec3{im[0] * sim.cell().length.x, im[1] * sim.cell().length.y,
                                        im[2] * sim.cell().length.z} + Vec3{1e-4, 0, 0};
  expect_diverged(sim, "overlap");
}

// The step checks the pass's forces between the pass and the integrator, inside its one OpenMP
// region (simulation.cpp): a step that fails the check leaves every particle as it was, bit for
// bit, on one thread and on a team, in place or with the first thread's copy of the state; and
// the steps after it give the same bits on every configuration (the copy is refreshed after a
// failed step, which may have advanced some of its blocks early).
TEST(Divergence, AFailedForceCheckMovesNoParticle) {
  struct Config {
    int threads;
    TeamExchange exchange;
  };
  std::vector<Particles> after_more;
  for (const Config& config : {Config{1, TeamExchange::kInPlace}, Config{2, TeamExchange::kInPlace},
                               Config{2, TeamExchange::kMirror}}) {
    const int threads = config.threads;
    SimulationOptions o;
    o.threads = threads;
    o.min_rows_for_threads = 0;  // the team even for this small system
    o.adaptive_threads = false;
    o.team_exchange = config.exchange;
    Simulation sim = testing::prepared_packing(1500, 200e3, testing::table2_model(), 5, 5e-2, o);
    ASSERT_GE(sim.pairs().size(), 2 * kReductionBlock);  // rows for both threads
    sim.set_velocity_gradient({0.05, 0.05, -0.1});
    ASSERT_TRUE(sim.run(3).ok());  // moving, with the workspace's marks kept
    const double overlap = sim.last_force_pass().max_overlap_ratio;
    ASSERT_GT(overlap, 0.0);
    const SimulationOptions sound = o;
    o.max_overlap_ratio = 0.5 * overlap;  // the next pass's overlaps are about the same: over it
    ASSERT_TRUE(sim.set_options(o).ok());
    const Particles before = sim.particles();
    const Status s = sim.step();
    EXPECT_EQ(s.code(), ErrorCode::kDiverged) << threads << " threads";
    EXPECT_NE(s.message().find("overlap"), std::string::npos) << s.message();
    const Particles& after = sim.particles();
    for (std::size_t k = 0; k < after.size(); ++k) {
      EXPECT_EQ(std::memcmp(&after.position[k], &before.position[k], sizeof(Vec3)), 0) << "particle " << k;
      EXPECT_EQ(std::memcmp(&after.velocity[k], &before.velocity[k], sizeof(Vec3)), 0) << "particle " << k;
      EXPECT_EQ(std::memcmp(&after.angular_velocity[k], &before.angular_velocity[k], sizeof(Vec3)), 0)
          << "particle " << k;
    }
    ASSERT_TRUE(sim.set_options(sound).ok());
    ASSERT_TRUE(sim.run(20).ok());
    after_more.push_back(sim.particles());
    const Particles& first = after_more.front();
    const Particles& last = after_more.back();
    EXPECT_EQ(std::memcmp(first.position.data(), last.position.data(), first.size() * sizeof(Vec3)), 0) << threads << " threads";
    EXPECT_EQ(std::memcmp(first.velocity.data(), last.velocity.data(), first.size() * sizeof(Vec3)), 0) << threads << " threads";
  }
}

}  // namespace
}  // namespace grainfit
