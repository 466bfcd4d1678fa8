#pragma once
// Centred finite differences (leapfrog) in translation and rotation, with optional Cundall
// local (non-viscous) damping. Each particle first gathers its contact forces from the pair
// table in row order (deterministic), then moves; positions are carried affinely with the cell.
#include <vector>

#include "grainfit/cell.hpp"
#include "grainfit/contacts.hpp"
#include "grainfit/forces.hpp"
#include "grainfit/particles.hpp"

namespace grainfit {

struct IntegrationResult {
  double kinetic_energy = 0;       ///< J, ½m·v² + ½J·ω² (fluctuating velocities, after the step)
  double max_speed2 = 0;           ///< m²/s², largest |v|² (divergence check)
  double max_displacement2 = 0;    ///< m², largest non-affine displacement since the list build
};

/// Advances all particles by dt. `damping`: Cundall coefficient in [0, 1); 0 is exactly
/// undamped. `position_at_build` and `length_at_build` give the reference of the displacement
/// check of the Verlet list. `summed_by`: the workspace of the contact pass that already summed
/// (some of) the resultants into particles.force/torque; null: gather every particle.
IntegrationResult integrate_particles(Particles& particles, const PairTable& pairs,
                                      const PeriodicCell& cell, double dt, double damping,
                                      const std::vector<Vec3>& position_at_build,
                                      const Vec3& length_at_build, bool threaded = true,
                                      const ForceWorkspace* summed_by = nullptr);

}  // namespace grainfit
