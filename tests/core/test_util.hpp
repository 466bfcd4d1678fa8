#pragma once
// Shared fixtures for the core tests: a two-sphere scene and small prepared packings.
#include <gtest/gtest.h>

#include "grainfit/preparation.hpp"
#include "grainfit/sample.hpp"
#include "grainfit/simulation.hpp"

namespace grainfit::testing {

/// Table 1, case 2 (Ec = 3e5 kPa, αs = 0.8, φc = 30°, αr = 1.25, ηr = 0.1).
inline ContactModel case2_model() {
  ContactModel m;
  m.Ec_Pa = 3e8;
  m.alpha_s = 0.8;
  m.alpha_r = 1.25;
  m.eta_r = 0.1;
  m.friction_angle_rad = deg_to_rad(30);
  return m;
}

/// Table 2 (Ec = 2e5 kPa, αs = 0.2, φc = 25°, αr = 7.5, ηr = 0.22).
inline ContactModel table2_model() {
  ContactModel m;
  m.Ec_Pa = 2e8;
  m.alpha_s = 0.2;
  m.alpha_r = 7.5;
  m.eta_r = 0.22;
  m.friction_angle_rad = deg_to_rad(25);
  return m;
}

/// A small packing compacted isotropically to Pc (no adhesion), at equilibrium within `uf`.
inline Simulation prepared_packing(std::size_t n, double Pc_Pa, const ContactModel& model,
                                   std::uint64_t seed = 1, double uf = 1e-3, SimulationOptions opt = {}) {
  SampleOptions so;
  so.n_particles = n;
  so.seed = seed;
  auto cloud = make_cloud(so);
  EXPECT_TRUE(cloud.ok()) << cloud.status().message();
  auto sim = Simulation::create(cloud.value().particles, cloud.value().cell, model, opt);
  EXPECT_TRUE(sim.ok()) << sim.status().message();
  Simulation s = std::move(sim).value();
  CompactionOptions co;
  co.Pc_Pa = Pc_Pa;
  co.uf_tolerance = uf;
  co.stress_tolerance = 1e-3;
  auto prep = prepare_sample(s, co);
  EXPECT_TRUE(prep.ok()) << prep.status().message();
  return s;
}

}  // namespace grainfit::testing
