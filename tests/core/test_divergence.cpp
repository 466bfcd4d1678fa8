// Divergence guards: NaN, runaway velocities and excessive overlaps are caught within a step and
// returned as kDiverged errors that name the likely cause, never a crash or a silent result.
#include <gtest/gtest.h>

#include <cmath>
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

}  // namespace
}  // namespace grainfit
