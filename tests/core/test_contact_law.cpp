// Two-sphere cases of the contact law (eqs. 1-8) against hand calculations.
#include <gtest/gtest.h>

#include <cmath>

#include "grainfit/contact_law.hpp"
#include "grainfit/material.hpp"
#include "test_util.hpp"

namespace grainfit {
namespace {

constexpr double kR1 = 0.02, kR2 = 0.015;

ContactLawParams params_for(const ContactModel& m, bool adhesive_model = false) {
  const ContactStiffness s = contact_stiffness(m, kR1, kR2);
  ContactLawParams p;
  p.kn = s.kn;
  p.ks = s.ks;
  p.kr = s.kr;
  p.ktw = s.ktw;
  p.tan_phi = m.tan_friction();
  p.roll_arm = s.roll_arm;
  p.adhesion = adhesive_model ? s.adhesion : 0.0;
  p.fragile = m.fragile_adhesion;
  return p;
}

ContactModel model() { return testing::case2_model(); }

ContactGeometry along_z(double overlap) {
  ContactGeometry g;
  g.normal = {0, 0, 1};
  g.overlap = overlap;
  g.arm_i = kR1 - overlap / 2;
  g.arm_j = kR2 - overlap / 2;
  return g;
}

TEST(ContactLaw, StiffnessesFollowEq5) {
  const ContactModel m = model();
  const ContactStiffness s = contact_stiffness(m, kR1, kR2);
  EXPECT_DOUBLE_EQ(s.kn, 2 * 3e8 * kR1 * kR2 / (kR1 + kR2));
  EXPECT_DOUBLE_EQ(s.ks, 0.8 * s.kn);
  EXPECT_DOUBLE_EQ(s.kr, 1.25 * kR1 * kR2 * s.ks);
  EXPECT_DOUBLE_EQ(s.roll_arm, 0.1 * kR2);
}

TEST(ContactLaw, NormalForceIsKnTimesOverlapAndCompressiveOnly) {
  const ContactLawParams p = params_for(model());
  for (double overlap : {1e-7, 1e-5, 3e-4}) {
    ContactState s;
    ContactForces f;
    ASSERT_TRUE(apply_contact_law(p, along_z(overlap), {}, 1e-6, s, f));
    EXPECT_DOUBLE_EQ(f.normal_force, p.kn * overlap);
    EXPECT_DOUBLE_EQ(f.force_on_j.z, p.kn * overlap);
    EXPECT_EQ(f.force_on_j.x, 0.0);
  }
  ContactState s;  // not adhesive: any gap ends the contact (eq. 1, compressive only)
  ContactForces f;
  EXPECT_FALSE(apply_contact_law(p, along_z(-1e-9), {}, 1e-6, s, f));
}

// Constant sliding velocity: |Fs| grows by Ks·v·dt each step, then stays at Fn·tanφc (eq. 2).
void check_shear_growth_and_saturation(double adhesion_N, bool adhesive) {
  const ContactModel m = model();
  ContactLawParams p = params_for(m);
  p.adhesion = adhesion_N;
  const double overlap = 1e-5, dt = 1e-6, vs = 0.05;
  const double limit = p.kn * overlap * p.tan_phi + (adhesive ? adhesion_N : 0.0);
  RelativeMotion mo;
  mo.contact_velocity = {vs, 0, 0};
  ContactState s;
  s.adhesive = adhesive;
  ContactForces f;
  const double per_step = p.ks * vs * dt;
  const int steps_to_limit = static_cast<int>(limit / per_step);
  for (int k = 1; k <= steps_to_limit; ++k) {
    ASSERT_TRUE(apply_contact_law(p, along_z(overlap), mo, dt, s, f));
    ASSERT_NEAR(-s.shear_force.x, k * per_step, 1e-12 * limit) << "step " << k;
  }
  for (int k = 0; k < 50; ++k) ASSERT_TRUE(apply_contact_law(p, along_z(overlap), mo, dt, s, f));
  // Non-fragile adhesion keeps the adhesive limit; fragile adhesion breaks at the first slip.
  const double final_limit = (adhesive && !p.fragile) ? limit : p.kn * overlap * p.tan_phi;
  EXPECT_NEAR(norm(s.shear_force), final_limit, 1e-12 * limit);
  EXPECT_LT(s.shear_force.x, 0.0);  // opposes the sliding of 2 relative to 1
  // The shear force acts at the contact point: torques −arm·n×Fs on both spheres.
  EXPECT_NEAR(f.torque_on_i.y, -(kR1 - overlap / 2) * s.shear_force.x, 1e-15);
  EXPECT_NEAR(f.torque_on_j.y, -(kR2 - overlap / 2) * s.shear_force.x, 1e-15);
}

TEST(ContactLaw, ShearGrowsThenSaturatesAtCoulomb) { check_shear_growth_and_saturation(0.0, false); }

TEST(ContactLaw, ShearLimitIncludesAdhesionUntilFragileBondBreaks) {
  const ContactModel m = model();
  const ContactLawParams p = params_for(m);
  const double adhesion = 0.5 * p.kn * 1e-5 * p.tan_phi;
  // Before the first slip the limit is Fn·tanφ + FsA (eq. 8): growth continues past Fn·tanφ.
  ContactLawParams q = p;
  q.adhesion = adhesion;
  q.fragile = false;
  ContactState s;
  s.adhesive = true;
  ContactForces f;
  RelativeMotion mo;
  mo.contact_velocity = {0.05, 0, 0};
  for (int k = 0; k < 5000; ++k) ASSERT_TRUE(apply_contact_law(q, along_z(1e-5), mo, 1e-6, s, f));
  EXPECT_NEAR(norm(s.shear_force), p.kn * 1e-5 * p.tan_phi + adhesion, 1e-9);
  EXPECT_TRUE(s.adhesive);
  check_shear_growth_and_saturation(adhesion, true);  // fragile: ends at Fn·tanφ
}

// Eq. 8 is applied with the signed normal force, |Fs| <= Fn·tanφc + FsA (Fn > 0 in compression),
// where the paper writes ‖Fn‖: the two agree on every compressed contact; on an adhesive contact
// in tension (possible only while adhesion is on, during compaction) the signed form lowers the
// shear strength as the bond is pulled, towards FsA − FnA·tanφc at the tensile limit, where ‖Fn‖
// would raise it. One case per sign, durable adhesion so that the limit is observed after slip.
double shear_limit_after_sliding(double overlap) {
  ContactLawParams p = params_for(model());
  p.adhesion = 2.0 * p.kn * 1e-5;  // FnA: the tension tested below stays well inside eq. 7
  p.fragile = false;
  ContactState s;
  s.adhesive = true;
  ContactForces f;
  RelativeMotion mo;
  mo.contact_velocity = {0.05, 0, 0};
  for (int k = 0; k < 20000; ++k) EXPECT_TRUE(apply_contact_law(p, along_z(overlap), mo, 1e-6, s, f));
  EXPECT_TRUE(s.adhesive);
  return norm(s.shear_force);
}

TEST(ContactLaw, Eq8InCompressionAddsFrictionToTheShearAdhesion) {
  const ContactLawParams p = params_for(model());
  const double overlap = 1e-5, fn = p.kn * overlap, adhesion = 2.0 * p.kn * 1e-5;
  EXPECT_NEAR(shear_limit_after_sliding(overlap), fn * p.tan_phi + adhesion, 1e-12 * adhesion);
}

TEST(ContactLaw, Eq8InTensionTakesTheSignedNormalForce) {
  const ContactLawParams p = params_for(model());
  const double overlap = -0.5e-5, fn = p.kn * overlap, adhesion = 2.0 * p.kn * 1e-5;  // Fn < 0: pulled
  const double limit = shear_limit_after_sliding(overlap);
  EXPECT_NEAR(limit, adhesion + fn * p.tan_phi, 1e-12 * adhesion);  // FsA − |Fn|·tanφc
  EXPECT_LT(limit, adhesion - 0.5 * std::abs(fn) * p.tan_phi);     // not FsA + |Fn|·tanφc
}

TEST(ContactLaw, RollingMomentGrowsThenSaturatesAtEtaFnRmin) {
  const ContactLawParams p = params_for(model());
  const double overlap = 1e-5, dt = 1e-6, spin = 2.0;
  RelativeMotion mo;
  mo.relative_spin = {0, spin, 0};  // tangential to n = z
  ContactState s;
  ContactForces f;
  const double limit = p.kn * overlap * 0.1 * kR2;
  const double per_step = p.kr * spin * dt;
  for (int k = 1; k * per_step < limit; ++k) {
    ASSERT_TRUE(apply_contact_law(p, along_z(overlap), mo, dt, s, f));
    ASSERT_NEAR(-s.rolling_moment.y, k * per_step, 1e-12 * limit);
  }
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(apply_contact_law(p, along_z(overlap), mo, dt, s, f));
  EXPECT_NEAR(norm(s.rolling_moment), limit, 1e-12 * limit);
  EXPECT_NEAR(f.torque_on_j.y, s.rolling_moment.y, 1e-18);   // +Mr on 2
  EXPECT_NEAR(f.torque_on_i.y, -s.rolling_moment.y, 1e-18);  // −Mr on 1
  // Spin about the normal is twisting, not rolling (eq. 4): no rolling increment.
  ContactState t;
  RelativeMotion twist;
  twist.relative_spin = {0, 0, spin};
  ASSERT_TRUE(apply_contact_law(p, along_z(overlap), twist, dt, t, f));
  EXPECT_EQ(norm(t.rolling_moment), 0.0);
}

TEST(ContactLaw, AdhesivePairHoldsExactlyUpToFnAThenSeparates) {
  ContactModel m = model();
  m.sigmaA_Pa = 50e3;
  const ContactLawParams p = params_for(m, true);
  const double fna = 50e3 * kR2 * kR2;  // eq. 6
  ASSERT_DOUBLE_EQ(p.adhesion, fna);
  const double gap_at_limit = fna / p.kn;
  ContactState s;
  s.adhesive = true;
  ContactForces f;
  // Pull apart in small increments: the tension equals Kn·δ while |Kn·δ| ≤ FnA (eq. 7).
  for (int k = 1; k <= 100; ++k) {
    // (the last increment stops one part in 1e12 short of the limit: Kn·(FnA/Kn) may round above FnA)
    const double overlap = -gap_at_limit * k / 100.0 * (1 - 1e-12);
    ASSERT_TRUE(apply_contact_law(p, along_z(overlap), {}, 1e-6, s, f)) << k;
    EXPECT_DOUBLE_EQ(f.normal_force, p.kn * overlap);
  }
  EXPECT_NEAR(f.normal_force, -fna, 1e-12 * fna);
  EXPECT_FALSE(apply_contact_law(p, along_z(-gap_at_limit * 1.0001), {}, 1e-6, s, f));
  // The same pull on a contact that is not adhesive separates at once.
  ContactState plain;
  EXPECT_FALSE(apply_contact_law(p, along_z(-gap_at_limit * 0.01), {}, 1e-6, plain, f));
}

TEST(ContactLaw, TwistingIsOffByDefaultAndElasticWhenOn) {
  ContactModel m = model();
  ContactLawParams p = params_for(m);
  EXPECT_EQ(p.ktw, 0.0);
  RelativeMotion mo;
  mo.relative_spin = {0, 0, 3.0};
  ContactState s;
  ContactForces f;
  ASSERT_TRUE(apply_contact_law(p, along_z(1e-5), mo, 1e-6, s, f));
  EXPECT_EQ(s.twisting_moment, 0.0);
  m.alpha_tw = 0.5;
  p = params_for(m);
  ASSERT_TRUE(apply_contact_law(p, along_z(1e-5), mo, 1e-6, s, f));
  EXPECT_DOUBLE_EQ(s.twisting_moment, -p.ktw * 3.0 * 1e-6);
  EXPECT_DOUBLE_EQ(f.torque_on_j.z, s.twisting_moment);
}

}  // namespace
}  // namespace grainfit
