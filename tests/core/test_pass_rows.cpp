// The contact pass runs its touching rows eight at a time in registers where the build has
// AVX-512 (step_eight, core/src/contact_rows_eight.hpp: gathered in row form, transposed into
// lanes and back) and the rest one at a time through the batch. On a real table, with adhesive, twisting, new and
// lost contacts, every row's history, flags and force must be the bits of the law run on that
// row alone (contact_law_batch_scalar), and the stress and stiffness sums those of a row-order
// sum of its results.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>
#include <random>

#include "grainfit/contact_law_simd.hpp"
#include "grainfit/forces.hpp"
#include "test_util.hpp"

namespace grainfit {
namespace {

double fma_or_not(double a, double b, double c) {
#ifdef __FMA__
  return std::fma(a, b, c);  // the pass's sums are written with FMAs where the target has them
#else
  return a * b + c;
#endif
}

template <class T>
bool same_bits(const T& a, const T& b) { return std::memcmp(&a, &b, sizeof(T)) == 0; }

void expect_rows_match_one_at_a_time(const ContactModel& m, const char* what) {
  Simulation sim = testing::prepared_packing(600, 200e3, m, 9, 5e-2);
  // Moving, with adhesion on: contacts that form now are adhesive and gather history.
  // Random velocities of 0.2 % of a diameter per step make and break contacts.
  sim.enable_adhesion();
  std::mt19937_64 g(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double speed = 2e-3 * sim.particles().mean_diameter() / sim.dt();
  for (Vec3& v : sim.mutable_particles().velocity) v = {speed * u(g), speed * u(g), speed * u(g)};
  ASSERT_TRUE(sim.run(20).ok()) << what;

  const PairTable before = sim.pairs();
  const Particles& p = sim.particles();
  const Vec3 L = sim.cell().length;
  Particles moved = p;
  PairTable got = before;
  ForceWorkspace ws;
  omp_set_num_threads(1);
  const ForcePassResult res = compute_contact_forces(m, true, moved, sim.cell(), sim.dt(), got, false, ws);

  const ContactBatchSetup setup = make_batch_setup(m, sim.cell().velocity_gradient, sim.dt());
  Sym3 stress;
  Vec3 stiffness;
  std::size_t kept = 0, adhesive = 0, fresh = 0, lost = 0, touching = 0;
  for (std::size_t r = 0; r < before.size(); ++r) {
    const std::uint32_t i = before.i[r], j = before.j[r];
    const Vec3 d = before.branch(r, p.position.data(), L);
    const double rsum = p.radius[i] + p.radius[j];
    const bool apart = d.x * d.x + d.y * d.y + d.z * d.z >= rsum * rsum && !(before.flags[r] & kAdhesive);
    bool holds = false;
    ContactBatch b;
    if (!apart) {
      ++kept;
      b.bx = &d.x;
      b.by = &d.y;
      b.bz = &d.z;
      b.ri[0] = p.radius[i];
      b.rj[0] = p.radius[j];
      const Vec3 dv = p.velocity[j] - p.velocity[i];
      b.dvx[0] = dv.x, b.dvy[0] = dv.y, b.dvz[0] = dv.z;
      b.wix[0] = p.angular_velocity[i].x, b.wiy[0] = p.angular_velocity[i].y, b.wiz[0] = p.angular_velocity[i].z;
      b.wjx[0] = p.angular_velocity[j].x, b.wjy[0] = p.angular_velocity[j].y, b.wjz[0] = p.angular_velocity[j].z;
      const bool was = before.flags[r] & kTouching;
      fresh += !was;
      const Vec3 fs = was ? before.shear_force[r] : Vec3{}, mr = was ? before.rolling_moment[r] : Vec3{};
      b.fsx[0] = fs.x, b.fsy[0] = fs.y, b.fsz[0] = fs.z;
      b.mrx[0] = mr.x, b.mry[0] = mr.y, b.mrz[0] = mr.z;
      b.mt[0] = was && m.twisting() ? before.twisting_moment[r] : 0.0;
      b.adhesive[0] = was ? ((before.flags[r] & kAdhesive) ? 1 : 0) : 1;  // adhesion is on
      b.holds[0] = 0;
      contact_law_batch_scalar(setup, b, 1);
      holds = b.holds[0] & 1u;
    }
    if (!holds) {
      lost += (before.flags[r] & kTouching) ? 1 : 0;
      EXPECT_EQ(got.flags[r], 0) << what << ", row " << r;
      EXPECT_TRUE(same_bits(got.shear_force[r], Vec3{}) && same_bits(got.force_on_j[r], Vec3{})) << what << ", row " << r;
      continue;
    }
    ++touching;
    adhesive += b.adhesive[0] & 1u;
    const Vec3 F{b.fx[0], b.fy[0], b.fz[0]};
    ASSERT_EQ(got.flags[r], (b.adhesive[0] & 1u) ? (kTouching | kAdhesive) : kTouching) << what << ", row " << r;
    ASSERT_TRUE(same_bits(got.shear_force[r], Vec3{b.fsx[0], b.fsy[0], b.fsz[0]})) << what << ", row " << r;
    ASSERT_TRUE(same_bits(got.rolling_moment[r], Vec3{b.mrx[0], b.mry[0], b.mrz[0]})) << what << ", row " << r;
    if (m.twisting()) {
      ASSERT_TRUE(same_bits(got.twisting_moment[r], b.mt[0])) << what << ", row " << r;
    }
    ASSERT_TRUE(same_bits(got.force_on_j[r], F)) << what << ", row " << r;
    stress.xx = fma_or_not(F.x, d.x, stress.xx);
    stress.yy = fma_or_not(F.y, d.y, stress.yy);
    stress.zz = fma_or_not(F.z, d.z, stress.zz);
    stress.yz = fma_or_not(0.5, fma_or_not(F.y, d.z, F.z * d.y), stress.yz);
    stress.xz = fma_or_not(0.5, fma_or_not(F.x, d.z, F.z * d.x), stress.xz);
    stress.xy = fma_or_not(0.5, fma_or_not(F.x, d.y, F.y * d.x), stress.xy);
    stiffness.x = fma_or_not(b.kn[0], b.nd2x[0], stiffness.x);
    stiffness.y = fma_or_not(b.kn[0], b.nd2y[0], stiffness.y);
    stiffness.z = fma_or_not(b.kn[0], b.nd2z[0], stiffness.z);
  }
  EXPECT_EQ(res.touching, touching) << what;
  EXPECT_EQ(res.lost, lost) << what;
  // One reduction block here (rows < kReductionBlock), so the pass's sums are one row-order sum.
  ASSERT_LT(before.size(), kReductionBlock) << what;
  EXPECT_TRUE(same_bits(res.stress_sum, stress)) << what;
  EXPECT_TRUE(same_bits(res.stiffness_sum, stiffness)) << what;
  // The cases were there: many groups of eight, adhesive and new contacts.
  EXPECT_GT(kept, 400u) << what;
  EXPECT_GT(adhesive, 50u) << what;
  EXPECT_GT(fresh, 0u) << what;
}

TEST(ContactPass, RowsGiveTheBitsOfOneContactAtATime) {
  ContactModel m = testing::table2_model();
  m.sigmaA_Pa = 2e4;
  expect_rows_match_one_at_a_time(m, "Table 2, adhesive");
  m.alpha_tw = 0.5;
  m.eta_tw = 0.3;
  expect_rows_match_one_at_a_time(m, "with twisting");
}

}  // namespace
}  // namespace grainfit
