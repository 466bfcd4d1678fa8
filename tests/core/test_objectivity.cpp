// Objectivity: a loaded pair turned rigidly keeps |Fs| and |Mr| (the stored vectors are carried
// into the new tangent plane every step, with the twist about the normal).
#include <gtest/gtest.h>

#include <cmath>

#include "grainfit/contact_law.hpp"
#include "grainfit/material.hpp"

namespace grainfit {
namespace {

// Rodrigues rotation of v about the unit axis u by angle a.
Vec3 rotate(const Vec3& v, const Vec3& u, double a) {
  return std::cos(a) * v + std::sin(a) * cross(u, v) + (1 - std::cos(a)) * dot(u, v) * u;
}

TEST(Objectivity, RigidRotationKeepsShearForceAndRollingMoment) {
  ContactModel m;
  const ContactStiffness st = contact_stiffness(m, 0.02, 0.02);
  ContactLawParams p;
  p.kn = st.kn;
  p.ks = st.ks;
  p.kr = st.kr;
  p.tan_phi = m.tan_friction();
  p.roll_arm = st.roll_arm;
  const double overlap = 1e-4;
  ContactState s;
  s.shear_force = {0.3 * p.kn * overlap * p.tan_phi, 0.2 * p.kn * overlap * p.tan_phi, 0};  // below Coulomb
  s.rolling_moment = {-0.2 * p.kn * overlap * st.roll_arm, 0.4 * p.kn * overlap * st.roll_arm, 0};
  const Vec3 fs0 = s.shear_force, mr0 = s.rolling_moment;
  const double fs_mag = norm(fs0), mr_mag = norm(mr0);

  // The pair turns as a rigid body at angular velocity Ω (not aligned with n): both spheres spin
  // at Ω and their contact points move together, so no relative motion exists at the contact.
  const Vec3 axis = (1.0 / std::sqrt(0.09 + 1 + 0.25)) * Vec3{0.3, 1.0, 0.5};
  const double omega = 50.0, dt = 2e-5;  // 1e-3 rad per step, 2 full turns
  const int steps = static_cast<int>(4 * M_PI / (omega * dt));
  RelativeMotion mo;
  mo.mean_spin = omega * axis;
  ContactForces f;
  double worst_fs = 0, worst_mr = 0;
  for (int k = 1; k <= steps; ++k) {
    ContactGeometry g;
    g.normal = rotate({0, 0, 1}, axis, omega * dt * k);
    g.overlap = overlap;
    g.arm_i = g.arm_j = 0.02 - overlap / 2;
    ASSERT_TRUE(apply_contact_law(p, g, mo, dt, s, f));
    worst_fs = std::max(worst_fs, std::abs(norm(s.shear_force) / fs_mag - 1));
    worst_mr = std::max(worst_mr, std::abs(norm(s.rolling_moment) / mr_mag - 1));
    ASSERT_LT(std::abs(dot(s.shear_force, g.normal)), 1e-12 * fs_mag);  // stays tangential
  }
  EXPECT_LT(worst_fs, 1e-9);
  EXPECT_LT(worst_mr, 1e-9);
  // The direction follows the rigid rotation too (first-order carrying: error O(Ω·dt) per turn).
  const Vec3 expected = rotate(fs0, axis, omega * dt * steps);
  EXPECT_LT(norm(s.shear_force - expected) / fs_mag, 2e-2);
  const Vec3 expected_m = rotate(mr0, axis, omega * dt * steps);
  EXPECT_LT(norm(s.rolling_moment - expected_m) / mr_mag, 2e-2);
}

TEST(Objectivity, DirectionErrorShrinksWithTheTimeStep) {
  // Halving the per-step rotation should roughly halve the drift of the carried direction.
  auto drift = [](double dt) {
    ContactState s;
    s.shear_force = {1.0, 0, 0};
    const Vec3 axis = (1.0 / std::sqrt(2.0)) * Vec3{0, 1, 1};
    const double omega = 10.0;
    const int steps = static_cast<int>(M_PI / 2 / (omega * dt));
    ContactLawParams p;
    p.kn = 1e6;
    p.tan_phi = 1e6;  // never slides
    RelativeMotion mo;
    mo.mean_spin = omega * axis;
    ContactForces f;
    for (int k = 1; k <= steps; ++k) {
      ContactGeometry g;
      g.normal = rotate({0, 0, 1}, axis, omega * dt * k);
      g.overlap = 1e-3;
      apply_contact_law(p, g, mo, dt, s, f);
    }
    return norm(s.shear_force - rotate({1.0, 0, 0}, axis, omega * dt * steps));
  };
  const double coarse = drift(1e-3), fine = drift(5e-4);
  EXPECT_LT(fine, 0.7 * coarse);
}

}  // namespace
}  // namespace grainfit
