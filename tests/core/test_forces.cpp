// The contact pass sums each particle's resultant as it walks the rows (forces.hpp); that sum
// must be the integrator's gather, bit for bit, on one thread and on a team (where particles
// whose rows fall to two threads are left to the gather, or on two threads continued by the
// second).
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cstring>

#include "test_util.hpp"

namespace grainfit {
namespace {

bool same_bits(const Vec3& a, const Vec3& b) { return std::memcmp(&a, &b, sizeof(Vec3)) == 0; }

// N = 1,500 splits its rows into a few blocks; at N = 4,000 the second of two threads has four,
// enough for it to continue the first thread's sums of the particles at the periodic wrap
// (ForceWorkspace::wait_for_first) instead of leaving them to the gather.
class PassSums : public ::testing::TestWithParam<std::size_t> {};

TEST_P(PassSums, AreTheGatherBitForBit) {
  const std::size_t n = GetParam();
  Simulation sim = testing::prepared_packing(n, 200e3, testing::table2_model(), 5, 5e-2);
  // A moving state: velocities and spins from a few undamped steps under a strain rate.
  sim.set_velocity_gradient({0.05, 0.05, -0.1});
  ASSERT_TRUE(sim.run(20).ok());
  ASSERT_GE(sim.pairs().size(), 2 * kReductionBlock);  // several blocks, so a team shares them

  // Reference: rows only, then the gather of integrate_particles (no workspace).
  const std::vector<Vec3> built = sim.particles().position;  // reference of the displacement check
  Particles ref_p = sim.particles();
  PairTable ref_t = sim.pairs();
  const ForcePassResult ref = compute_contact_forces(sim.model(), false, ref_p, sim.cell(), sim.dt(), ref_t, false);
  (void)integrate_particles(ref_p, ref_t, sim.cell(), sim.dt(), 0.0, built, sim.cell().length, false);

  for (int threads : {1, 2, 3}) {
    omp_set_num_threads(threads);
    Particles p = sim.particles();
    PairTable t = sim.pairs();
    ForceWorkspace ws;
    const ForcePassResult got = compute_contact_forces(sim.model(), false, p, sim.cell(), sim.dt(), t, true, ws);
    EXPECT_EQ(std::memcmp(&got.stress_sum, &ref.stress_sum, sizeof(Sym3)), 0) << threads << " threads";
    EXPECT_EQ(got.touching, ref.touching);
    std::size_t summed = 0;
    for (std::size_t k = 0; k < p.size(); ++k) {
      if (!ws.summed.empty() && !ws.summed[k]) continue;  // left to the gather
      ++summed;
      ASSERT_TRUE(same_bits(p.force[k], ref_p.force[k])) << "particle " << k << ", " << threads << " threads";
      ASSERT_TRUE(same_bits(p.torque[k], ref_p.torque[k])) << "particle " << k << ", " << threads << " threads";
    }
    EXPECT_GT(summed, p.size() / 2);
    if (threads > 1) {
      EXPECT_LT(summed, p.size()) << "no particle was left to the gather";
    }
    if (threads == 2 && n >= 4000) {
      EXPECT_TRUE(std::any_of(ws.wait_for_first.begin(), ws.wait_for_first.end(), [](int w) { return w > 0; }))
          << "no sum was continued by the second thread";
    }
    // The integrator completes the others from the rows, with the same bits.
    (void)integrate_particles(p, t, sim.cell(), sim.dt(), 0.0, built, sim.cell().length, true, &ws);
    for (std::size_t k = 0; k < p.size(); ++k) {
      ASSERT_TRUE(same_bits(p.force[k], ref_p.force[k])) << "particle " << k << ", " << threads << " threads";
      ASSERT_TRUE(same_bits(p.velocity[k], ref_p.velocity[k])) << "particle " << k << ", " << threads << " threads";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Forces, PassSums, ::testing::Values(std::size_t{1500}, std::size_t{4000}));

}  // namespace
}  // namespace grainfit
