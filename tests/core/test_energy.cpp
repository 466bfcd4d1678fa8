// Energy: an undamped, frictionless, elastic collision of two spheres conserves kinetic energy
// after separation, with an error that converges as the time step shrinks.
#include <gtest/gtest.h>

#include <cmath>

#include "grainfit/simulation.hpp"

namespace grainfit {
namespace {

// Kinetic energy lost or gained in one head-on (or oblique) collision, relative.
double collision_energy_error(double dt_fraction, double offset_m) {
  Particles p;
  p.add({0.3, 0.3, 0.3}, 0.02, 2650);
  p.add({0.36, 0.3 + offset_m, 0.3}, 0.015, 2650);
  p.velocity[0] = {1.0, 0, 0};
  p.velocity[1] = {-0.5, 0, 0};
  PeriodicCell cell;
  cell.length = cell.reference_length = {0.6, 0.6, 0.6};
  ContactModel m;
  m.friction_angle_rad = 0;  // frictionless
  m.alpha_r = 0;             // no rolling resistance
  SimulationOptions o;
  o.damping = 0;
  auto sim_or = Simulation::create(p, cell, m, o);
  EXPECT_TRUE(sim_or.ok()) << sim_or.status().message();
  Simulation sim = std::move(sim_or).value();
  // Fix the step from the contact stiffness (eq. 20 for this pair in contact), scaled.
  const ContactStiffness s = contact_stiffness(m, 0.02, 0.015);
  const double dt = dt_fraction * std::sqrt(sim.particles().mass[1] / s.kn);
  o.fixed_dt_s = dt;
  sim_or = Simulation::create(p, cell, m, o);
  sim = std::move(sim_or).value();
  auto energy = [&] {
    double e = 0;
    for (std::size_t k = 0; k < 2; ++k) e += 0.5 * sim.particles().mass[k] * norm2(sim.particles().velocity[k]);
    return e;
  };
  const double e0 = energy();
  bool touched = false;
  for (int k = 0; k < 2'000'000; ++k) {
    EXPECT_TRUE(sim.step().ok());
    const bool touching = sim.pairs().touching_count() > 0;
    touched = touched || touching;
    if (touched && !touching) break;
  }
  EXPECT_TRUE(touched);
  return std::abs(energy() / e0 - 1.0);
}

TEST(Energy, ElasticFrictionlessCollisionConservesEnergy) {
  // Leapfrog is symplectic: no drift while in contact, and the error left after separation
  // comes from where the contact starts and ends within a step. At 1/20 of sqrt(m/Kn) it is
  // well below 1 %; it must shrink as the step shrinks.
  const double coarse = collision_energy_error(0.1, 0.0);
  const double medium = collision_energy_error(0.05, 0.0);
  const double fine = collision_energy_error(0.0125, 0.0);
  EXPECT_LT(medium, 1e-2);
  EXPECT_LT(fine, 1e-3);
  EXPECT_LT(fine, coarse);
  const double oblique = collision_energy_error(0.0125, 0.01);
  EXPECT_LT(oblique, 1e-3);
}

}  // namespace
}  // namespace grainfit
