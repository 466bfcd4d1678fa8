// Critical time step (eq. 20) against the analytic per-particle eigenvalues, and the stability
// of real packings below and above the bound.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "grainfit/sample.hpp"
#include "grainfit/servo.hpp"
#include "test_util.hpp"

namespace grainfit {
namespace {

// A sphere touched by six identical spheres along ±x, ±y, ±z (Σ n⊗n = 2 I: isotropic).
Simulation six_neighbours(const ContactModel& m) {
  const double r = 0.02, gap = 2 * r - 1e-5;
  Particles p;
  const Vec3 c{0.3, 0.3, 0.3};
  p.add(c, r, 2650);
  const Vec3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (const Vec3& a : axes) p.add(c + gap * a, r, 2650);
  PeriodicCell cell;
  cell.length = cell.reference_length = {0.6, 0.6, 0.6};
  SimulationOptions o;
  o.fixed_dt_s = 1e-7;
  auto sim = Simulation::create(p, cell, m, o);
  EXPECT_TRUE(sim.ok()) << sim.status().message();
  Simulation s = std::move(sim).value();
  EXPECT_TRUE(s.step().ok());  // forms the six contacts
  EXPECT_EQ(s.pairs().touching_count(), 6u);
  return s;
}

TEST(Timestep, LargestEigenvalueClosedForm) {
  Sym3 a{4, 1, 2, 0.5, -0.3, 0.7};  // eigenvalues checked against the characteristic polynomial
  const double l = largest_eigenvalue(a);
  const double det = [&] {
    const double xx = a.xx - l, yy = a.yy - l, zz = a.zz - l;
    return xx * (yy * zz - a.yz * a.yz) - a.xy * (a.xy * zz - a.yz * a.xz) + a.xz * (a.xy * a.yz - yy * a.xz);
  }();
  EXPECT_NEAR(det, 0.0, 1e-9);
  EXPECT_GT(l, 4.0);  // ≥ the largest diagonal entry
  EXPECT_DOUBLE_EQ(largest_eigenvalue(Sym3{3, 3, 3, 0, 0, 0}), 3.0);
}

// Eqs. 21-22 for Nc identical contacts spread isotropically. With Σ n⊗n = (Nc/3) I exactly,
// translation gives Nc·Kn(1 + 2αs)/(3M) and rotation Nc·Kn(5αs + 5αrn + 2.5αtw)/(3M); the
// paper prints both without the 1/3 (a common factor, so its comparisons of the two hold).
TEST(Timestep, SixContactsMatchEqs21And22) {
  for (double alpha_s : {0.2, 0.8}) {
    for (double alpha_r : {0.0, 1.25, 7.5}) {
      ContactModel m;
      m.alpha_s = alpha_s;
      m.alpha_r = alpha_r;
      m.alpha_tw = 0.3;
      Simulation s = six_neighbours(m);
      const double r = 0.02, M = s.particles().mass[0];
      const double kn = contact_stiffness(m, r, r).kn;
      const double alpha_rn = alpha_r * alpha_s;  // Kr = αrn·r²·Kn for equal radii (appendix)
      const double nc = 6;
      const double lambda_u = nc * kn * (1 + 2 * alpha_s) / (3 * M);
      const double lambda_t = nc * kn * (5 * alpha_s + 5 * alpha_rn + 2.5 * m.alpha_tw) / (3 * M);
      const CriticalTimestep ct = critical_timestep(s.particles(), s.cell(), s.pairs(), m);
      EXPECT_EQ(ct.particle, 0u);
      EXPECT_NEAR(ct.lambda_max, std::max(lambda_u, lambda_t), 1e-9 * ct.lambda_max)
          << "alpha_s " << alpha_s << " alpha_r " << alpha_r;
      EXPECT_EQ(ct.rotational, lambda_t > lambda_u);
      EXPECT_NEAR(ct.dt_critical_s, std::sqrt(2.0 / ct.lambda_max), 1e-15);
      // The Kn-only estimate sees the translational normal part alone: 2Kn/M here.
      const CriticalTimestep kn_only = critical_timestep(s.particles(), s.cell(), s.pairs(), m, TimestepMethod::kNormalOnly);
      EXPECT_NEAR(kn_only.lambda_max, 2 * kn / M, 1e-9 * kn_only.lambda_max);
    }
  }
}

// Eq. 20's λmax of every particle, summed here independently from eqs. 12 and 16 over the
// touching rows: the value critical_timestep must find without evaluating every particle.
struct EveryParticle {
  double lambda_max = 0;
  std::size_t particle = 0;
  bool rotational = false;
  std::size_t contacts = 0;
};
EveryParticle largest_of_every_particle(const Particles& p, const PeriodicCell& cell, const PairTable& t,
                                        const ContactModel& m) {
  std::vector<Sym3> kt(p.size()), kr(p.size());
  const auto add = [](Sym3& a, double s, const Vec3& n, double iso) {
    a.xx += s * n.x * n.x + iso;
    a.yy += s * n.y * n.y + iso;
    a.zz += s * n.z * n.z + iso;
    a.yz += s * n.y * n.z;
    a.xz += s * n.x * n.z;
    a.xy += s * n.x * n.y;
  };
  EveryParticle out;
  for (std::size_t r = 0; r < t.size(); ++r) {
    if (!(t.flags[r] & kTouching)) continue;
    ++out.contacts;
    const Vec3 d = t.branch(r, p.position.data(), cell.length);
    const Vec3 n = (1.0 / norm(d)) * d;
    for (std::uint32_t k : {t.i[r], t.j[r]}) {
      const ContactStiffness c = contact_stiffness(m, p.radius[t.i[r]], p.radius[t.j[r]]);
      const double tangential = p.radius[k] * p.radius[k] * c.ks + c.kr;
      add(kt[k], c.kn - c.ks, n, c.ks);                 // eq. 12
      add(kr[k], c.ktw - tangential, n, tangential);    // eq. 16
    }
  }
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double lt = largest_eigenvalue(kt[k]) * p.inv_mass[k], lr = largest_eigenvalue(kr[k]) * p.inv_inertia[k];
    if (std::max(lt, lr) > out.lambda_max) {
      out.lambda_max = std::max(lt, lr);
      out.particle = k;
      out.rotational = lr > lt;
    }
  }
  return out;
}

// critical_timestep evaluates the matrices and their closed-form eigenvalues only where a
// particle's bound allows it to hold the largest (timestep.cpp); on a polydisperse packing with
// twisting stiffness (both matrices full), the particle, the value and the mode must be those of
// evaluating every particle.
TEST(Timestep, PrunedSearchFindsTheLargestOfAllParticles) {
  ContactModel m = testing::table2_model();
  m.alpha_tw = 0.5;
  Simulation sim = testing::prepared_packing(400, 200e3, m, 11, 5e-2);
  const EveryParticle every = largest_of_every_particle(sim.particles(), sim.cell(), sim.pairs(), m);
  ASSERT_GT(every.contacts, sim.particles().size());
  const CriticalTimestep ct = critical_timestep(sim.particles(), sim.cell(), sim.pairs(), m);
  EXPECT_EQ(ct.particle, every.particle);
  EXPECT_EQ(ct.rotational, every.rotational);
  // Sums in another order (and contracted differently): a few ulp apart.
  EXPECT_NEAR(ct.lambda_max, every.lambda_max, 1e-12 * every.lambda_max);
}

// The same through the first contacts of a compaction, where the particle that sets the time
// step has one or two contacts: with two, the largest rotational eigenvalue (the plane normal to
// both) is double and equals the particle's bound, and the closed form can land a few 1e-9 above
// it. A cut at the λ found then skipped that very particle (dt from the next one, 0 where none
// was left); the cut is at a lower bound (timestep.cpp).
TEST(Timestep, PrunedSearchFindsTheLargestThroughTheFirstContacts) {
  const ContactModel m = testing::table2_model();
  SampleOptions so;
  so.n_particles = 400;
  so.seed = 7;
  auto cloud = make_cloud(so);
  ASSERT_TRUE(cloud.ok()) << cloud.status().message();
  auto created = Simulation::create(cloud.value().particles, cloud.value().cell, m, SimulationOptions{});
  ASSERT_TRUE(created.ok()) << created.status().message();
  Simulation sim = std::move(created).value();
  sim.mutable_cell().velocity_gradient = {-2, -2, -2};  // 1/s, isotropic compression
  std::size_t checked = 0;
  for (int k = 0; k < 60; ++k) {
    const EveryParticle every = largest_of_every_particle(sim.particles(), sim.cell(), sim.pairs(), m);
    if (every.contacts > 0) {
      ++checked;
      const CriticalTimestep ct = critical_timestep(sim.particles(), sim.cell(), sim.pairs(), m);
      ASSERT_EQ(ct.particle, every.particle) << "check " << k << ", " << every.contacts << " contacts";
      // Where the largest eigenvalue is double, acos(r) runs at r = −1, where it is not
      // differentiable: a rounding δ ≈ 1e-16 of r moves φ by √(2δ)/3 ≈ 5e-9 and λ by
      // 2p·sin(π/3)·5e-9 with p ≈ λ/3, some 3e-9 relative between two summation orders.
      ASSERT_NEAR(ct.lambda_max, every.lambda_max, 1e-7 * every.lambda_max) << "check " << k;
    }
    ASSERT_TRUE(sim.run(50).ok());
  }
  EXPECT_GT(checked, 50u);
}

// On a team each thread sums the bounds of a range of rows, added up after (timestep.cpp): the
// particle, λ and the mode must be those of one thread, bit for bit. Besides the packing as it
// is, the last particle with a contact is made a hundred times lighter, or given a hundredth of
// its inertia, so that the largest λ (translational or rotational) is that of a particle whose
// rows fall to the last thread: one that a team summing only the first thread's bounds would
// prune.
TEST(Timestep, OnATeamTheSameAsOnOneThread) {
  const ContactModel m = testing::table2_model();
  const Simulation sim = testing::prepared_packing(1500, 200e3, m, 5, 5e-2);
  ASSERT_GT(sim.pairs().size(), 4096u);  // above the threshold for the team
  std::size_t last = 0;  // the last particle with a contact
  const PairTable& rows = sim.pairs();
  for (std::size_t r = 0; r < rows.size(); ++r)
    if (rows.flags[r] & kTouching) last = std::max<std::size_t>(last, rows.j[r]);
  ASSERT_GT(last, sim.particles().size() * 9 / 10);
  Particles light = sim.particles(), slender = sim.particles();
  light.inv_mass[last] *= 100;
  slender.inv_inertia[last] *= 100;
  const Particles* const states[] = {&sim.particles(), &light, &slender};
  for (TimestepMethod method : {TimestepMethod::kEq20, TimestepMethod::kNormalOnly}) {
    for (const Particles* p : states) {
      const CriticalTimestep one = critical_timestep(*p, sim.cell(), sim.pairs(), m, method, false);
      const bool rotational = method == TimestepMethod::kEq20 && p == &slender;
      if (p == &light || rotational) {
        ASSERT_EQ(one.particle, last);
        ASSERT_EQ(one.rotational, rotational);
      }
      for (int threads : {2, 3}) {
        omp_set_num_threads(threads);
        const CriticalTimestep team = critical_timestep(*p, sim.cell(), sim.pairs(), m, method, true);
        EXPECT_EQ(team.particle, one.particle) << threads << " threads";
        EXPECT_EQ(team.rotational, one.rotational);
        EXPECT_EQ(std::memcmp(&team.lambda_max, &one.lambda_max, sizeof(double)), 0) << threads << " threads";
        EXPECT_EQ(std::memcmp(&team.dt_critical_s, &one.dt_critical_s, sizeof(double)), 0);
      }
    }
  }
}

TEST(Timestep, ContactlessEstimateIsFiniteAndConservative) {
  Particles p;
  p.add({0.1, 0.1, 0.1}, 0.02, 2650);
  p.add({0.4, 0.4, 0.4}, 0.014, 2650);
  PeriodicCell cell;
  cell.length = cell.reference_length = {0.6, 0.6, 0.6};
  auto sim = Simulation::create(p, cell, ContactModel{}, SimulationOptions{});
  ASSERT_TRUE(sim.ok());
  const CriticalTimestep ct = sim.value().critical();
  EXPECT_FALSE(ct.from_contacts);
  EXPECT_GT(ct.dt_critical_s, 0);
  EXPECT_TRUE(std::isfinite(ct.dt_critical_s));
  EXPECT_EQ(ct.particle, 1u);  // the smallest sphere is the stiffest relative to its inertia
}

// Runs a stressed Table 2 packing (αr = 7.5, rotation governs) at a fraction of the eq. 20
// bound under the stress servo; returns the status after `steps` steps.
Status run_at_safety(double safety, int steps, double* max_ke = nullptr, double* max_spin = nullptr) {
  Simulation base = testing::prepared_packing(150, 200e3, testing::table2_model(), 3, 1e-2);
  SimulationOptions o = base.options();
  o.dt_safety = safety;
  Simulation sim = base;
  if (Status s = sim.set_options(o); !s) return s;
  sim.refresh_timestep();  // safety × the bound of this state, 0.8 (the preparation's) included
  CellServo servo({AxisTarget{AxisControl::kStress, 200e3}, AxisTarget{AxisControl::kStress, 200e3},
                   AxisTarget{AxisControl::kStrainRate, -0.05}}, ServoOptions{});
  double ke = 0, spin = 0;
  for (int k = 0; k < steps; ++k) {
    if (Status s = sim.step(); !s) return s;
    servo.apply(sim);
    ke = std::max(ke, sim.kinetic_energy());
    for (std::size_t b = 0; b < sim.particles().size(); ++b)
      spin = std::max(spin, norm(sim.particles().angular_velocity[b]) * sim.particles().radius[b]);
  }
  if (max_ke) *max_ke = ke;
  if (max_spin) *max_spin = spin;
  return Status::Ok();
}

TEST(Timestep, PackingIsStableAtPaperSafetyAndBlowsUpAtFiveTimesTheBound) {
  double ke = 0, spin = 0, ke3 = 0, spin3 = 0;
  const Status stable = run_at_safety(0.8, 4000, &ke, &spin);
  EXPECT_TRUE(stable.ok()) << stable.message();
  EXPECT_LT(ke, 1e-2);  // J; quasi-static shear of a 150-sphere packing stays far below this
  // At 3× the bound only the rotational modes (αr = 7.5 makes rotation govern) are unstable,
  // and the plastic rolling limit caps their growth: no blow-up, but spurious spins an order of
  // magnitude above the stable run's — the hidden failure the paper warns of (§2.2).
  const Status rotational = run_at_safety(3.0, 4000, &ke3, &spin3);
  EXPECT_TRUE(rotational.ok()) << rotational.message();
  EXPECT_GT(spin3, 10 * spin);
  // At 5× translation is unstable too: particles are ejected and the run stops with an error.
  const Status unstable = run_at_safety(5.0, 4000);
  ASSERT_FALSE(unstable.ok());
  EXPECT_EQ(unstable.code(), ErrorCode::kDiverged);
  EXPECT_NE(unstable.message().find("time step"), std::string::npos) << unstable.message();
}

}  // namespace
}  // namespace grainfit
