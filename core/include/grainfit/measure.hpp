#pragma once
// Macroscopic measurements, soil mechanics signs (compression positive, εv > 0 contraction).
// The axial direction of a triaxial test is z; x and y are lateral.
#include <cstddef>

#include "grainfit/cell.hpp"
#include "grainfit/contacts.hpp"
#include "grainfit/particles.hpp"

namespace grainfit {

struct Measurements {
  Sym3 stress_Pa;                 ///< Love-Weber: (1/V) Σ F⊗branch, symmetric part
  double p_Pa = 0;                ///< mean stress, tr σ / 3
  double q_Pa = 0;                ///< σ_zz − (σ_xx + σ_yy)/2 (σ1 − σ3 on a triaxial path)
  double sigma_axial_Pa = 0;      ///< σ_zz
  double sigma_lateral_Pa = 0;    ///< (σ_xx + σ_yy)/2
  Vec3 strain;                    ///< log strain per axis, compression positive
  double eps_v = 0;               ///< volumetric log strain, contraction positive
  double porosity = 0;            ///< 1 − V_solid/V_cell (overlaps neglected)
  double coordination = 0;        ///< 2·contacts/particles
  double mechanical_coordination = 0;  ///< same, rattlers (fewer than 2 contacts) removed
  double unbalanced_force = 0;    ///< Uf = mean |resultant force| / mean |contact force|
  double kinetic_energy_J = 0;    ///< fluctuating translational + rotational
  double inertia_number = 0;      ///< I = |ε̇_a|·d̄·sqrt(ρ/p), axial rate
  std::size_t contacts = 0;
};

/// Measures the state left by the last step (forces of the last contact pass, velocities after
/// integration). `kinetic_energy_J` is passed in by the caller that has it.
Measurements measure(const Particles& particles, const PeriodicCell& cell,
                     const PairTable& pairs, double kinetic_energy_J);

/// Love-Weber stress (Pa, compression positive) recomputed from the pair table's forces and
/// the current positions.
/// This is the definition the outputs use. The force pass also sums F⊗branch while it computes
/// the forces (ForcePassResult::stress_sum, what the servo reads every step, at no extra pass over
/// the rows); on the same positions the two agree to round-off
/// (Stress.TheServosStressIsTheLoveWeberSumToRoundOff).
Sym3 love_weber_stress(const Particles& particles, const PeriodicCell& cell, const PairTable& pairs);

/// Stress from the forces crossing the plane x_axis = coordinate (contacts whose branch
/// segment crosses it), divided by the cell's cross-section: σ_axis,axis, compression positive.
/// Equals the Love-Weber value for a packing in static equilibrium (it averages to it).
double plane_stress(const Particles& particles, const PeriodicCell& cell, const PairTable& pairs,
                    int axis, double coordinate);

/// sin φ = (σ1 − σ3)/(σ1 + σ3), returned in degrees.
double mobilised_friction_deg(double sigma1, double sigma3);

}  // namespace grainfit
