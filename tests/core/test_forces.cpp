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

// The pass's run() on the two threads of an OpenMP region.
void run_on_openmp_pair(ContactPassTeam& pass) {
#pragma omp parallel num_threads(2)
  pass.run(omp_get_thread_num(), omp_get_num_threads());
}

// N = 1,500 splits its rows into a few blocks; at N = 4,000 the second of two threads has four,
// enough for it to continue the first thread's sums of the particles at the periodic wrap
// (ForceWorkspace::wait_for_first) instead of leaving them to the gather.
class PassSums : public ::testing::TestWithParam<std::size_t> {};

// A moving state of n spheres: velocities and spins from a few undamped steps under a strain rate.
Simulation moving_packing(std::size_t n) {
  Simulation sim = testing::prepared_packing(n, 200e3, testing::table2_model(), 5, 5e-2);
  sim.set_velocity_gradient({0.05, 0.05, -0.1});
  EXPECT_TRUE(sim.run(20).ok());
  return sim;
}

// The pass with workspace `ws` on `threads` threads, then the integrator's gather of what it
// left, against rows only and the gather of everything (no workspace), bit for bit. Returns
// how many particles the pass summed itself. `staged` (two threads): the first thread stages
// its sums for the second's particles and hands them over (StagedSums), as it does with its
// copy of the state (StateMirror::on; the copy itself is left empty, so its rows read the
// particles' arrays).
std::size_t expect_pass_is_the_gather(const Simulation& sim, const PairTable& table, ForceWorkspace& ws, int threads,
                                      bool staged = false) {
  const std::vector<Vec3> built = sim.particles().position;  // reference of the displacement check
  Particles ref_p = sim.particles();
  PairTable ref_t = table;
  const ForcePassResult ref = compute_contact_forces(sim.model(), false, ref_p, sim.cell(), sim.dt(), ref_t, false);
  const IntegrationResult ref_step = integrate_particles(ref_p, ref_t, sim.cell(), sim.dt(), 0.0, built, sim.cell().length, false);

  omp_set_num_threads(threads);
  Particles p = sim.particles();
  PairTable t = table;
  ws.mirror.on = staged && threads == 2;
  const ForcePassResult got = compute_contact_forces(sim.model(), false, p, sim.cell(), sim.dt(), t, true, ws);
  EXPECT_EQ(std::memcmp(&got.stress_sum, &ref.stress_sum, sizeof(Sym3)), 0) << threads << " threads";
  EXPECT_EQ(got.touching, ref.touching);
  std::size_t summed = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (!ws.summed.empty() && !ws.summed[k]) continue;  // left to the gather
    ++summed;
    EXPECT_TRUE(same_bits(p.force[k], ref_p.force[k]) && same_bits(p.torque[k], ref_p.torque[k]))
        << "particle " << k << ", " << threads << " threads";
  }
  if (threads > 1) {
    // Each block's list of the particles its rows read that a later thread advances: thread
    // t's blocks are its team_share, its particles its advance_share (the list is only read
    // ahead, so a wrong one would change no result, only the speed).
    const std::size_t blocks = (table.size() + kReductionBlock - 1) / kReductionBlock;
    EXPECT_EQ(ws.remote.size(), blocks);
    std::size_t listed = 0;
    for (int u = 0; u < threads; ++u) {
      const auto [k0, own_end] = advance_share(table, p.size(), threads, u);
      const auto [b0, b1] = team_share(blocks, threads, u);
      // The particles of the threads before u have no row on u or after it (i < j): no
      // integrator reads rows another thread writes.
      EXPECT_EQ(k0 % 8, 0u) << "thread " << u << "'s particles start at a lane group";
      std::size_t before = 0;
      for (std::size_t r = b0 * kReductionBlock; r < table.size(); ++r) before += table.i[r] < k0;
      EXPECT_EQ(before, 0u) << "rows of thread " << u << " or after with a particle of the threads before";
      if (u > 0) {
        EXPECT_EQ(k0, advance_share(table, p.size(), threads, u - 1).second);
      }
      // The resultants thread u zeroes (on a pass that keeps the marks): every particle it
      // advances once, those another thread adds to (a bit of adders not its own) among the
      // cross runs, which it zeroes first. No particle is missing (it would keep the last
      // step's resultant) or zeroed by a thread that does not advance it.
      std::vector<int> zeroed(p.size(), 0);
      for (const auto* runs : {&ws.cross_zero[u], &ws.own_zero[u]})
        for (const auto& [first, last] : *runs)
          for (std::size_t k = first; k < last; ++k) zeroed[k] += runs == &ws.cross_zero[u] ? 2 : 1;
      const std::uint8_t own_bit = static_cast<std::uint8_t>(u < 8 ? 1u << u : 0u);
      for (std::size_t k = k0; k < own_end; ++k)
        EXPECT_EQ(zeroed[k], (ws.adders[k] & ~own_bit) != 0 ? 2 : 1) << "particle " << k << ", thread " << u;
      EXPECT_EQ(std::count(zeroed.begin(), zeroed.end(), 0), static_cast<std::ptrdiff_t>(p.size() - (own_end - k0)));
      for (std::size_t b = b0; b < b1 && b < ws.remote.size(); ++b) {
        std::vector<std::uint32_t> expected;
        for (std::size_t r = b * kReductionBlock; r < std::min(table.size(), (b + 1) * kReductionBlock); ++r)
          for (const std::uint32_t k : {table.i[r], table.j[r]})
            if (k >= own_end) expected.push_back(k);
        std::sort(expected.begin(), expected.end());
        expected.erase(std::unique(expected.begin(), expected.end()), expected.end());
        EXPECT_EQ(ws.remote[b], expected) << "block " << b << ", " << threads << " threads";
        listed += expected.size();
      }
    }
    EXPECT_GT(listed, 0u) << threads << " threads";
    EXPECT_TRUE(ws.remote[blocks - 1].empty()) << "the last thread advances no particle after its own";
  }
  if (threads == 2) {
    // Staged: the particles of the first thread's rows that the second advances, each handed
    // over once, after the first thread's last block that reaches it; the first thread's own
    // sums are back to +0 for the next pass. Derived on two threads whether staged or not.
    const StagedSums& st = ws.staged;
    const std::size_t blocks = (table.size() + kReductionBlock - 1) / kReductionBlock;
    const std::size_t first_blocks = team_share(blocks, 2, 0).second;
    EXPECT_EQ(st.first, advance_share(table, p.size(), 2, 1).first);
    std::vector<std::uint32_t> reached;
    std::vector<std::size_t> last_block(p.size(), 0);
    for (std::size_t b = 0; b < first_blocks; ++b)
      for (const std::uint32_t k : ws.remote[b]) {
        reached.push_back(k);
        last_block[k] = b;
      }
    std::sort(reached.begin(), reached.end());
    reached.erase(std::unique(reached.begin(), reached.end()), reached.end());
    EXPECT_EQ(st.particles, reached);
    EXPECT_FALSE(reached.empty());
    std::vector<int> handed(st.particles.size(), 0);
    for (std::size_t b = 0; b < st.hand_over_after.size(); ++b)
      for (const std::uint32_t s : st.hand_over_after[b]) {
        ++handed[s];
        EXPECT_EQ(b, last_block[st.particles[s]]) << "slot " << s;
      }
    EXPECT_TRUE(std::all_of(handed.begin(), handed.end(), [](int h) { return h == 1; }));
    const Vec3 zero{};
    for (std::size_t q = 0; q < st.force.size(); ++q)
      EXPECT_TRUE(same_bits(st.force[q], zero) && same_bits(st.torque[q], zero)) << "staged sum " << q << " left";
  }
  // The integrator completes the others from the rows, with the same bits, and its sums over
  // the particles (split among the threads by advance_share, inside blocks) are the same too.
  const IntegrationResult step = integrate_particles(p, t, sim.cell(), sim.dt(), 0.0, built, sim.cell().length, true, &ws);
  ws.mirror.on = false;
  for (std::size_t k = 0; k < p.size(); ++k)
    EXPECT_TRUE(same_bits(p.force[k], ref_p.force[k]) && same_bits(p.velocity[k], ref_p.velocity[k]))
        << "particle " << k << ", " << threads << " threads";
  EXPECT_EQ(std::memcmp(&step.kinetic_energy, &ref_step.kinetic_energy, sizeof(double)), 0) << threads << " threads";
  EXPECT_EQ(std::memcmp(&step.max_speed2, &ref_step.max_speed2, sizeof(double)), 0) << threads << " threads";
  EXPECT_EQ(std::memcmp(&step.max_displacement2, &ref_step.max_displacement2, sizeof(double)), 0) << threads << " threads";
  return summed;
}

TEST_P(PassSums, AreTheGatherBitForBit) {
  const std::size_t n = GetParam();
  const Simulation sim = moving_packing(n);
  ASSERT_GE(sim.pairs().size(), 2 * kReductionBlock);  // several blocks, so a team shares them
  for (const auto& [threads, staged] : {std::pair{1, false}, {2, false}, {2, true}, {3, false}}) {
    ForceWorkspace ws;
    const std::size_t summed = expect_pass_is_the_gather(sim, sim.pairs(), ws, threads, staged);
    EXPECT_GT(summed, n / 2);
    if (threads > 1) {
      EXPECT_LT(summed, n) << "no particle was left to the gather";
      // The integrator visits the list of them, not every particle's mark.
      std::vector<std::uint32_t> left;
      for (std::size_t k = 0; k < n; ++k)
        if (!ws.summed[k]) left.push_back(static_cast<std::uint32_t>(k));
      EXPECT_EQ(ws.unsummed, left) << threads << " threads";
      // Those the thread of their first rows began (a prefix of the row-order sum), which the
      // integrator completed above.
      std::size_t prefixes = 0;
      for (std::size_t k = 0; k < n; ++k) prefixes += !ws.summed[k] && ws.adders[k] != 0;
      EXPECT_GT(prefixes, 0u) << threads << " threads";
    }
    if (threads == 2 && n >= 4000) {
      EXPECT_TRUE(std::any_of(ws.wait_for_first.begin(), ws.wait_for_first.end(), [](int w) { return w > 0; }))
          << "no sum was continued by the second thread";
    }
  }
}

// The workspace keeps which particles the pass sums between passes, until the table's rows
// (PairTable::gather_version) or the team size change: one workspace through passes on two
// tables (the second without the first 300 rows, so that every row moves to another place and
// the particles near the thread boundary change) and team sizes must give the gather's bits.
TEST_P(PassSums, KeptInTheWorkspaceFollowTheTableAndTheTeam) {
  const std::size_t n = GetParam();
  const Simulation sim = moving_packing(n);
  PairTable shorter = sim.pairs();
  const std::size_t drop = 300;
  for (auto* v : {&shorter.i, &shorter.j}) v->erase(v->begin(), v->begin() + drop);
  shorter.image.erase(shorter.image.begin(), shorter.image.begin() + drop);
  shorter.flags.erase(shorter.flags.begin(), shorter.flags.begin() + drop);
  shorter.shear_force.erase(shorter.shear_force.begin(), shorter.shear_force.begin() + drop);
  shorter.rolling_moment.erase(shorter.rolling_moment.begin(), shorter.rolling_moment.begin() + drop);
  shorter.twisting_moment.erase(shorter.twisting_moment.begin(), shorter.twisting_moment.begin() + drop);
  shorter.force_on_j.erase(shorter.force_on_j.begin(), shorter.force_on_j.begin() + drop);
  shorter.torque.erase(shorter.torque.begin(), shorter.torque.begin() + 2 * drop);
  shorter.build_gather_index(n);
  ASSERT_NE(shorter.gather_version, sim.pairs().gather_version);
  ForceWorkspace ws;
  // Kept, kept (staged), a new team, the team of before (staged), staged or not on kept marks.
  for (const auto& [threads, staged] : {std::pair{2, false}, {2, true}, {3, false}, {2, true}, {2, false}})
    (void)expect_pass_is_the_gather(sim, sim.pairs(), ws, threads, staged);
  (void)expect_pass_is_the_gather(sim, shorter, ws, 2, true);  // new rows
  (void)expect_pass_is_the_gather(sim, shorter, ws, 2);
  (void)expect_pass_is_the_gather(sim, sim.pairs(), ws, 2, true);  // the first rows again
}

// Two threads: the second may advance, before the barrier, the particle blocks the first
// thread's remaining rows do not touch (AdvanceTeam::run_early). Done on this thread as each
// team thread would: the blocks it moved early and the rest after give the bits of one thread,
// and undo() puts the early ones back exactly.
TEST(EarlyAdvance, GivesTheSameBitsAndCanBeUndone) {
  const std::size_t n = 4000;  // the first thread has several blocks, the second some it never touches
  const Simulation sim = moving_packing(n);
  const std::vector<Vec3> built = sim.particles().position;
  Particles ref_p = sim.particles();
  PairTable ref_t = sim.pairs();
  (void)compute_contact_forces(sim.model(), false, ref_p, sim.cell(), sim.dt(), ref_t, false);
  const IntegrationResult ref = integrate_particles(ref_p, ref_t, sim.cell(), sim.dt(), 0.0, built, sim.cell().length, false);

  omp_set_num_threads(2);
  for (const bool fail : {false, true}) {
    Particles p = sim.particles();
    PairTable t = sim.pairs();
    ForceWorkspace ws;
    ContactPassTeam pass(sim.model(), false, p, sim.cell(), sim.dt(), t, true, ws);
    ASSERT_TRUE(pass.team());
    run_on_openmp_pair(pass);
    pass.finish();
    const std::size_t blocks = (t.size() + kReductionBlock - 1) / kReductionBlock;
    const int first_blocks = static_cast<int>(team_share(blocks, 2, 0).second);
    ASSERT_GE(first_blocks, 3);
    AdvanceTeam advance(p, t, sim.cell(), sim.dt(), 0.0, built, sim.cell().length, true, &ws);
    // The first thread is still on its last block: what its last block touches must wait.
    const std::atomic<int> first_done{first_blocks - 1};
    const Particles before = p;
    const std::atomic<int> arrived{1};  // the barrier after the rows: only this thread there yet
    advance.run_early(1, 2, first_done, arrived, 2);
    std::size_t moved = 0;
    for (std::size_t k = 0; k < n; ++k) moved += std::memcmp(&p.position[k], &before.position[k], sizeof(Vec3)) != 0;
    EXPECT_GT(moved, 0u) << "no block was advanced early";
    for (std::size_t b = 0; b < ws.last_reader.size(); ++b) {
      if (ws.last_reader[b] < first_blocks - 1) continue;
      for (std::size_t k = b * kParticleBlock; k < std::min(n, (b + 1) * kParticleBlock); ++k)
        ASSERT_EQ(std::memcmp(&p.position[k], &before.position[k], sizeof(Vec3)), 0) << "particle " << k << " moved early";
    }
    if (fail) {
      advance.undo(0);
      advance.undo(1);
      for (std::size_t k = 0; k < n; ++k) {
        ASSERT_EQ(std::memcmp(&p.position[k], &before.position[k], sizeof(Vec3)), 0) << "particle " << k;
        ASSERT_EQ(std::memcmp(&p.velocity[k], &before.velocity[k], sizeof(Vec3)), 0) << "particle " << k;
        ASSERT_EQ(std::memcmp(&p.angular_velocity[k], &before.angular_velocity[k], sizeof(Vec3)), 0) << "particle " << k;
      }
      continue;
    }
    advance.run(0, 2);
    advance.run(1, 2);
    const IntegrationResult got = advance.finish();
    for (std::size_t k = 0; k < n; ++k)
      ASSERT_TRUE(same_bits(p.position[k], ref_p.position[k]) && same_bits(p.velocity[k], ref_p.velocity[k]) &&
                  same_bits(p.angular_velocity[k], ref_p.angular_velocity[k]))
          << "particle " << k;
    EXPECT_EQ(std::memcmp(&got.kinetic_energy, &ref.kinetic_energy, sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(&got.max_displacement2, &ref.max_displacement2, sizeof(double)), 0);
  }
  omp_set_num_threads(1);
}

INSTANTIATE_TEST_SUITE_P(Forces, PassSums, ::testing::Values(std::size_t{1500}, std::size_t{4000}));

}  // namespace
}  // namespace grainfit
