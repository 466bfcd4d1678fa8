// Stress: the Love-Weber average over contacts agrees with the stress carried across planes of
// the cell (the boundary definition) for a packing in static equilibrium, and the measured
// state is consistent.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "grainfit/forces.hpp"
#include "grainfit/measure.hpp"
#include "test_util.hpp"

namespace grainfit {
namespace {

TEST(Stress, LoveWeberMatchesPlaneStressAtEquilibrium) {
  Simulation sim = testing::prepared_packing(300, 100e3, testing::case2_model(), 5, 1e-3);
  const Measurements m = sim.measure();
  ASSERT_LT(m.unbalanced_force, 1e-3);
  EXPECT_NEAR(m.p_Pa, 100e3, 1e3);  // the servo's tolerance (1e-3) plus the last-step change
  const Sym3 lw = love_weber_stress(sim.particles(), sim.cell(), sim.pairs());
  const double diag[3] = {lw.xx, lw.yy, lw.zz};
  for (int axis = 0; axis < 3; ++axis) {
    const double L = sim.cell().length[axis];
    double mean = 0;
    for (int k = 0; k < 10; ++k) {
      const double plane = plane_stress(sim.particles(), sim.cell(), sim.pairs(), axis, (k + 0.37) * L / 10);
      // Each plane carries the same force up to the unbalanced forces of the particles between
      // two planes (Uf < 1e-3 of a contact force, ~N/10 particles per slab): a few per cent at most.
      EXPECT_NEAR(plane, diag[axis], 0.03 * diag[axis]) << "axis " << axis << " plane " << k;
      mean += plane / 10;
    }
    // The average over planes is the Love-Weber value itself.
    EXPECT_NEAR(mean, diag[axis], 0.01 * diag[axis]) << "axis " << axis;
  }
  // The step's own stress (used by the servo) is the same tensor, from the positions one step
  // earlier (particles moved by ~1e-9 of the branch lengths since).
  const Sym3 fast = sim.stress();
  EXPECT_NEAR(fast.xx, lw.xx, 1e-7 * lw.xx);
  EXPECT_NEAR(fast.zz, lw.zz, 1e-7 * lw.zz);
}

// The two stresses of the code are one definition: the force pass sums F⊗branch as it computes
// the forces (for the servo, every step, at no extra cost), love_weber_stress sums the stored
// forces again for the outputs. On the same positions they must agree to round-off (the pass
// writes its sums with FMAs, the output sum without; ~1e-16 per term over ~500 contacts).
TEST(Stress, TheServosStressIsTheLoveWeberSumToRoundOff) {
  Simulation sim = testing::prepared_packing(300, 100e3, testing::case2_model(), 5, 1e-3);
  Particles particles = sim.particles();
  PairTable pairs = sim.pairs();
  const ForcePassResult pass =
      compute_contact_forces(sim.model(), false, particles, sim.cell(), sim.dt(), pairs, false);
  ASSERT_GT(pass.touching, 100u);
  Sym3 fast = pass.stress_sum;
  fast *= 1.0 / sim.cell().volume();
  const Sym3 lw = love_weber_stress(particles, sim.cell(), pairs);
  const double scale = std::abs(lw.xx + lw.yy + lw.zz) / 3;
  for (auto [a, b] : {std::pair{fast.xx, lw.xx}, {fast.yy, lw.yy}, {fast.zz, lw.zz}, {fast.yz, lw.yz},
                      {fast.xz, lw.xz}, {fast.xy, lw.xy}})
    EXPECT_NEAR(a, b, 1e-12 * scale);
}

TEST(Stress, MeasurementsAreConsistent) {
  Simulation sim = testing::prepared_packing(300, 100e3, testing::case2_model(), 6, 1e-2);
  const Measurements m = sim.measure();
  EXPECT_GT(m.porosity, 0.3);
  EXPECT_LT(m.porosity, 0.5);
  EXPECT_NEAR(m.coordination, 2.0 * m.contacts / 300.0, 1e-12);
  EXPECT_GE(m.mechanical_coordination, m.coordination);
  EXPECT_NEAR(m.q_Pa, m.sigma_axial_Pa - m.sigma_lateral_Pa, 1e-9);
  EXPECT_NEAR(m.eps_v, 0.0, 1e-12);  // the strain origin is reset after preparation
  EXPECT_NEAR(mobilised_friction_deg(3.0, 1.0), 30.0, 1e-12);  // sin φ = 2/4
}

}  // namespace
}  // namespace grainfit
