// Periodicity: a pair that straddles any face, edge or corner of the cell feels the same forces
// as the same pair inside it, including the affine part D·branch of the relative velocity.
#include <gtest/gtest.h>

#include <cmath>

#include "grainfit/simulation.hpp"

namespace grainfit {
namespace {

struct PairResult {
  Vec3 force, torque_i, torque_j;
  bool touching = false;
};

// A sheared, rolling pair around `centre`; one step, then the contact's forces.
PairResult pair_forces(const Vec3& centre, const Vec3& gradient) {
  const Vec3 branch{0.025, 0.02, 0.018};  // |b| = 0.0366 < 0.02 + 0.017
  Particles p;
  PeriodicCell cell;
  cell.length = cell.reference_length = {0.4, 0.5, 0.6};
  p.add(cell.wrap(centre - 0.5 * branch), 0.02, 2650);
  p.add(cell.wrap(centre + 0.5 * branch), 0.017, 2650);
  p.velocity[0] = {0.01, -0.02, 0.005};
  p.velocity[1] = {-0.01, 0.03, 0.0};
  p.angular_velocity[0] = {1.0, 2.0, -0.5};
  p.angular_velocity[1] = {-2.0, 0.5, 1.5};
  cell.velocity_gradient = gradient;
  ContactModel m;
  SimulationOptions o;
  o.fixed_dt_s = 1e-6;
  auto sim_or = Simulation::create(p, cell, m, o);
  EXPECT_TRUE(sim_or.ok()) << sim_or.status().message();
  Simulation sim = std::move(sim_or).value();
  for (int k = 0; k < 5; ++k) EXPECT_TRUE(sim.step().ok());
  PairResult r;
  const PairTable& t = sim.pairs();
  for (std::size_t row = 0; row < t.size(); ++row) {
    if (!(t.flags[row] & kTouching)) continue;
    // Report in the orientation particle 0 → particle 1.
    const double sign = t.i[row] == 0 ? 1.0 : -1.0;
    r.force = sign * t.force_on_j[row];
    // One contact: each particle's resultant torque is this contact's torque on it.
    r.torque_i = sim.particles().torque[0];
    r.torque_j = sim.particles().torque[1];
    r.touching = true;
  }
  return r;
}

void expect_same(const Vec3& a, const Vec3& b, double scale, const std::string& where) {
  EXPECT_NEAR(a.x, b.x, 1e-9 * scale) << where;
  EXPECT_NEAR(a.y, b.y, 1e-9 * scale) << where;
  EXPECT_NEAR(a.z, b.z, 1e-9 * scale) << where;
}

TEST(Periodicity, PairAcrossEveryFaceEdgeAndCornerMatchesInside) {
  const Vec3 gradient{0.5, -0.3, -1.0};
  const PairResult inside = pair_forces({0.2, 0.25, 0.3}, gradient);
  ASSERT_TRUE(inside.touching);
  const double fscale = norm(inside.force), tscale = norm(inside.torque_i) + norm(inside.torque_j);
  const Vec3 L{0.4, 0.5, 0.6};
  int cases = 0;
  for (int a = -1; a <= 1; ++a)
    for (int b = -1; b <= 1; ++b)
      for (int c = -1; c <= 1; ++c) {
        if (a == 0 && b == 0 && c == 0) continue;
        // Centre the pair on the face/edge/corner selected by (a, b, c).
        const Vec3 centre{a == 0 ? 0.2 : (a < 0 ? 0.0 : L.x), b == 0 ? 0.25 : (b < 0 ? 0.0 : L.y),
                          c == 0 ? 0.3 : (c < 0 ? 0.0 : L.z)};
        const PairResult across = pair_forces(centre, gradient);
        const std::string where = "boundary case (" + std::to_string(a) + "," + std::to_string(b) + "," + std::to_string(c) + ")";
        ASSERT_TRUE(across.touching) << where;
        expect_same(across.force, inside.force, fscale, where);
        expect_same(across.torque_i, inside.torque_i, tscale, where);
        expect_same(across.torque_j, inside.torque_j, tscale, where);
        ++cases;
      }
  EXPECT_EQ(cases, 26);
}

TEST(Periodicity, AffineVelocityEntersTheShearForce) {
  // The same pair with and without a cell velocity gradient: the shear force differs by the
  // affine relative velocity D·branch (tangential part) times Ks·dt per step.
  const PairResult still = pair_forces({0.2, 0.25, 0.3}, {0, 0, 0});
  const PairResult moving = pair_forces({0.2, 0.25, 0.3}, {0.5, -0.3, -1.0});
  EXPECT_GT(norm(moving.force - still.force), 1e-6 * norm(still.force));
}

TEST(Periodicity, CellSmallerThanTheInteractionRangeIsRejected) {
  Particles p;
  p.add({0.01, 0.01, 0.01}, 0.02, 2650);
  p.add({0.05, 0.05, 0.05}, 0.02, 2650);
  PeriodicCell cell;
  cell.length = cell.reference_length = {0.085, 0.2, 0.2};  // x below 2·(2·0.02 + 0.004 skin) = 0.088
  auto sim = Simulation::create(p, cell, ContactModel{}, SimulationOptions{});
  ASSERT_FALSE(sim.ok());
  EXPECT_EQ(sim.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(sim.status().message().find("too small"), std::string::npos) << sim.status().message();
}

}  // namespace
}  // namespace grainfit
