// Critical time step (eq. 20) against the analytic per-particle eigenvalues, and the stability
// of real packings below and above the bound.
#include <gtest/gtest.h>

#include <cmath>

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

// critical_timestep evaluates the closed-form eigenvalue only where a particle's bounds allow
// it to hold the largest (timestep.cpp); on a polydisperse packing with twisting stiffness
// (both matrices full), the particle, the value and the mode must be those of evaluating every
// particle, here summed independently from eqs. 12 and 16.
TEST(Timestep, PrunedSearchFindsTheLargestOfAllParticles) {
  ContactModel m = testing::table2_model();
  m.alpha_tw = 0.5;
  Simulation sim = testing::prepared_packing(400, 200e3, m, 11, 5e-2);
  const Particles& p = sim.particles();
  const PairTable& t = sim.pairs();
  std::vector<Sym3> kt(p.size()), kr(p.size());
  const auto add = [](Sym3& a, double s, const Vec3& n, double iso) {
    a.xx += s * n.x * n.x + iso;
    a.yy += s * n.y * n.y + iso;
    a.zz += s * n.z * n.z + iso;
    a.yz += s * n.y * n.z;
    a.xz += s * n.x * n.z;
    a.xy += s * n.x * n.y;
  };
  std::size_t contacts = 0;
  for (std::size_t r = 0; r < t.size(); ++r) {
    if (!(t.flags[r] & kTouching)) continue;
    ++contacts;
    const Vec3 d = t.branch(r, p.position.data(), sim.cell().length);
    const Vec3 n = (1.0 / norm(d)) * d;
    for (std::uint32_t k : {t.i[r], t.j[r]}) {
      const ContactStiffness c = contact_stiffness(m, p.radius[t.i[r]], p.radius[t.j[r]]);
      const double tangential = p.radius[k] * p.radius[k] * c.ks + c.kr;
      add(kt[k], c.kn - c.ks, n, c.ks);                 // eq. 12
      add(kr[k], c.ktw - tangential, n, tangential);    // eq. 16
    }
  }
  ASSERT_GT(contacts, p.size());
  double best = 0;
  std::size_t at = 0;
  bool rotational = false;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double lt = largest_eigenvalue(kt[k]) * p.inv_mass[k], lr = largest_eigenvalue(kr[k]) * p.inv_inertia[k];
    if (std::max(lt, lr) > best) {
      best = std::max(lt, lr);
      at = k;
      rotational = lr > lt;
    }
  }
  const CriticalTimestep ct = critical_timestep(p, sim.cell(), t, m);
  EXPECT_EQ(ct.particle, at);
  EXPECT_EQ(ct.rotational, rotational);
  // Sums in another order (and contracted differently): a few ulp apart.
  EXPECT_NEAR(ct.lambda_max, best, 1e-12 * best);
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
