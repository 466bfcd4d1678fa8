// The list rebuild searches and merges on the OpenMP team (neighbors.hpp); the table it builds,
// rows, images, carried history and gather index, must be the one-thread table byte for byte,
// for every team size.
#include <gtest/gtest.h>
#include <omp.h>

#include <cstring>

#include "test_util.hpp"

namespace grainfit {
namespace {

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

void expect_same_table(const PairTable& a, const PairTable& b, int threads) {
  EXPECT_TRUE(same_bytes(a.i, b.i)) << threads << " threads";
  EXPECT_TRUE(same_bytes(a.j, b.j)) << threads << " threads";
  EXPECT_TRUE(same_bytes(a.image, b.image)) << threads << " threads";
  EXPECT_TRUE(same_bytes(a.flags, b.flags)) << threads << " threads";
  EXPECT_TRUE(same_bytes(a.shear_force, b.shear_force)) << threads << " threads";
  EXPECT_TRUE(same_bytes(a.rolling_moment, b.rolling_moment)) << threads << " threads";
  EXPECT_TRUE(same_bytes(a.twisting_moment, b.twisting_moment)) << threads << " threads";
  EXPECT_TRUE(same_bytes(a.force_on_j, b.force_on_j)) << threads << " threads";
  EXPECT_TRUE(same_bytes(a.torque, b.torque)) << threads << " threads";
  EXPECT_TRUE(same_bytes(a.particle_offset, b.particle_offset)) << threads << " threads";
  EXPECT_TRUE(same_bytes(a.entry, b.entry)) << threads << " threads";
}

TEST(Neighbors, TeamRebuildIsTheOneThreadTable) {
  Simulation sim = testing::prepared_packing(2500, 200e3, testing::table2_model(), 3, 5e-2);
  // Moved since the last build, with history on the touching rows, and a larger skin so that
  // pairs come and go between the old table and the new one.
  sim.set_velocity_gradient({0.05, 0.05, -0.1});
  ASSERT_TRUE(sim.run(50).ok());
  const double skin = 0.3 * sim.particles().mean_diameter();

  Particles p1 = sim.particles();
  PairTable t1 = sim.pairs();
  NeighborList serial;
  ASSERT_TRUE(serial.rebuild(p1, sim.cell(), skin, t1, false).ok());
  ASSERT_GT(t1.touching_count(), 1000u);
  ASSERT_NE(t1.size(), sim.pairs().size());  // rows were added or dropped

  const int saved = omp_get_max_threads();
  for (int threads : {1, 2, 3}) {
    omp_set_num_threads(threads);
    Particles p = sim.particles();
    PairTable t = sim.pairs();
    NeighborList team;
    ASSERT_TRUE(team.rebuild(p, sim.cell(), skin, t, true).ok());
    expect_same_table(t1, t, threads);
    EXPECT_TRUE(same_bytes(p1.position, p.position)) << threads << " threads";  // wrapped alike
    // Again into the same list: its scratch (and the table it keeps for the next rebuild) reused.
    PairTable again = t;
    ASSERT_TRUE(team.rebuild(p, sim.cell(), skin, again, true).ok());
    expect_same_table(t1, again, threads);
  }
  omp_set_num_threads(saved);
}

}  // namespace
}  // namespace grainfit
