#pragma once
// Particle state as a structure of arrays: one contiguous array per quantity, indexed by
// particle. Spheres only, so there is no orientation: the contact law needs angular velocities
// alone (eqs. 2-4), never an attitude.
#include <cstdint>
#include <vector>

#include "grainfit/status.hpp"
#include "grainfit/vec3.hpp"

namespace grainfit {

struct Particles {
  std::vector<Vec3> position;          ///< m, centre; kept inside the cell at each list rebuild
  std::vector<Vec3> velocity;          ///< m/s, fluctuation about the cell's affine field D·x
  std::vector<Vec3> angular_velocity;  ///< rad/s
  std::vector<Vec3> force;             ///< N, resultant contact force of the last step
  std::vector<Vec3> torque;            ///< N·m, resultant contact torque of the last step
  std::vector<double> radius;          ///< m
  std::vector<double> mass;            ///< kg
  std::vector<double> inv_mass;        ///< 1/kg
  std::vector<double> inv_inertia;     ///< 1/(kg·m²), sphere: J = 2/5·m·r²
  std::vector<std::uint32_t> id;       ///< stable identifier (index at creation)

  std::size_t size() const { return radius.size(); }
  /// Appends a sphere at rest. Density in kg/m³.
  void add(const Vec3& centre, double radius_m, double density_kg_m3);
  /// Sets every particle's density (mass, inverse mass and inertia follow).
  void set_density(double density_kg_m3);
  double max_radius() const;
  double min_radius() const;
  double mean_diameter() const;
  double solid_volume() const;  ///< Σ 4/3 π r³, m³
  /// Reorders all arrays by `order` (order[k] = old index of the new k-th particle).
  void permute(const std::vector<std::uint32_t>& order);
  /// Checks sizes agree and radii, masses are positive and finite.
  Status validate() const;
};

}  // namespace grainfit
