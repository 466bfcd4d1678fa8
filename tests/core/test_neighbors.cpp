// The list rebuild searches and merges on the OpenMP team (neighbors.hpp); the table it builds,
// rows, images, carried history and gather index, must be the one-thread table byte for byte,
// for every team size.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>
#include <set>
#include <tuple>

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

// A packing moved since its last list build, with history on the touching rows; rebuilt below
// with a larger skin (kSkin mean diameters), so that pairs come and go between the old table and
// the new one.
constexpr double kSkin = 0.3;
Simulation moved_packing(std::size_t n, std::uint64_t seed) {
  Simulation sim = testing::prepared_packing(n, 200e3, testing::table2_model(), seed, 5e-2);
  sim.set_velocity_gradient({0.05, 0.05, -0.1});
  EXPECT_TRUE(sim.run(50).ok());
  return sim;
}

TEST(Neighbors, TeamRebuildIsTheOneThreadTable) {
  Simulation sim = moved_packing(2500, 3);
  const double skin = kSkin * sim.particles().mean_diameter();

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

// The table holds every pair i < j whose minimum-image distance is below R_i + R_j + skin, with
// that image, and no other: against all N(N − 1)/2 pairs, on packings whose cells have three
// bins or fewer along each axis (N = 200: each bin row scanned whole) and more (N = 2,500: the
// runs of bins bx − 1 … bx + 1 wrap at both ends of a row).
TEST(Neighbors, ListHoldsExactlyThePairsWithinReach) {
  for (std::size_t n : {200u, 2500u}) {
    Simulation sim = moved_packing(n, 5);
    const double skin = kSkin * sim.particles().mean_diameter();
    Particles p = sim.particles();
    PairTable t = sim.pairs();
    NeighborList list;
    ASSERT_TRUE(list.rebuild(p, sim.cell(), skin, t, false).ok());
    const PeriodicCell& cell = sim.cell();
    // Bins per axis as the rebuild makes them (edge over 2·Rmax + skin): both cases covered.
    for (int k = 0; k < 3; ++k) {
      const int bins = static_cast<int>(std::floor(cell.length[k] / (2 * p.max_radius() + skin)));
      if (n == 200) EXPECT_LE(bins, 3) << "axis " << k;
      else EXPECT_GE(bins, 4) << "axis " << k;
    }
    using Row = std::tuple<std::uint32_t, std::uint32_t, int, int, int>;
    std::set<Row> expected, found;
    for (std::uint32_t i = 0; i < p.size(); ++i)
      for (std::uint32_t j = i + 1; j < p.size(); ++j) {
        const Vec3 raw = p.position[j] - p.position[i];
        const Vec3 d = cell.minimum_image(raw);
        const double reach = p.radius[i] + p.radius[j] + skin;
        if (std::fma(d.z, d.z, std::fma(d.x, d.x, d.y * d.y)) >= reach * reach) continue;
        int im[3];
        for (int k = 0; k < 3; ++k) im[k] = static_cast<int>(std::lround((d[k] - raw[k]) / cell.length[k]));
        expected.insert({i, j, im[0], im[1], im[2]});
      }
    for (std::size_t r = 0; r < t.size(); ++r) {
      found.insert({t.i[r], t.j[r], t.image[r][0], t.image[r][1], t.image[r][2]});
      if (r > 0) {
        EXPECT_LT(std::make_pair(t.i[r - 1], t.j[r - 1]), std::make_pair(t.i[r], t.j[r])) << "rows sorted by (i, j)";
      }
    }
    EXPECT_EQ(found.size(), t.size()) << "no row twice";
    EXPECT_GT(expected.size(), 2 * n) << n << " particles";
    EXPECT_TRUE(found == expected) << n << " particles: " << found.size() << " rows, " << expected.size() << " pairs within reach";
  }
}

}  // namespace
}  // namespace grainfit
