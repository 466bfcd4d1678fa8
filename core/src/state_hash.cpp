#include "grainfit/state_hash.hpp"

#include "grainfit/simulation.hpp"

namespace grainfit {

std::uint64_t state_hash(const Simulation& s) {
  const Particles& p = s.particles();
  std::uint64_t h = fnv1a(p.position.data(), p.position.size() * sizeof(Vec3));
  h = fnv1a(p.velocity.data(), p.velocity.size() * sizeof(Vec3), h);
  h = fnv1a(p.angular_velocity.data(), p.angular_velocity.size() * sizeof(Vec3), h);
  h = fnv1a(s.pairs().shear_force.data(), s.pairs().shear_force.size() * sizeof(Vec3), h);
  h = fnv1a(s.pairs().rolling_moment.data(), s.pairs().rolling_moment.size() * sizeof(Vec3), h);
  const Vec3 L = s.cell().length;
  return fnv1a(&L, sizeof L, h);
}

}  // namespace grainfit
