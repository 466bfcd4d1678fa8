#include "grainfit/measure.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "grainfit/material.hpp"

namespace grainfit {
namespace {

inline Vec3 branch(const Particles& particles, const PeriodicCell& cell, const PairTable& pairs,
                   std::size_t r) {
  return pairs.branch(r, particles.position.data(), cell.length);
}

}  // namespace

Sym3 love_weber_stress(const Particles& particles, const PeriodicCell& cell, const PairTable& pairs) {
  Sym3 s;
  for (std::size_t r = 0; r < pairs.size(); ++r) {
    if (!(pairs.flags[r] & kTouching)) continue;
    const Vec3 d = branch(particles, cell, pairs, r);
    const Vec3& F = pairs.force_on_j[r];
    s.xx += F.x * d.x;
    s.yy += F.y * d.y;
    s.zz += F.z * d.z;
    s.yz += 0.5 * (F.y * d.z + F.z * d.y);
    s.xz += 0.5 * (F.x * d.z + F.z * d.x);
    s.xy += 0.5 * (F.x * d.y + F.y * d.x);
  }
  s *= 1.0 / cell.volume();
  return s;
}

double plane_stress(const Particles& particles, const PeriodicCell& cell, const PairTable& pairs,
                    int axis, double coordinate) {
  const double L = cell.length[axis];
  double sum = 0;
  for (std::size_t r = 0; r < pairs.size(); ++r) {
    if (!(pairs.flags[r] & kTouching)) continue;
    const Vec3 d = branch(particles, cell, pairs, r);
    // Segment from x_i to x_i + d along `axis`, tested against every periodic copy of the plane.
    const double a = particles.position[pairs.i[r]][axis];
    const double lo = std::min(a, a + d[axis]), hi = std::max(a, a + d[axis]);
    const double first = coordinate + L * std::ceil((lo - coordinate) / L);
    for (double c = first; c < hi; c += L) {
      // Force from the lower side on the upper side, along the axis: compression positive.
      sum += (d[axis] > 0 ? 1.0 : -1.0) * pairs.force_on_j[r][axis];
    }
  }
  const double area = cell.volume() / L;
  return sum / area;
}

double mobilised_friction_deg(double sigma1, double sigma3) {
  if (!(sigma1 + sigma3 > 0)) return 0.0;
  return rad_to_deg(std::asin(std::clamp((sigma1 - sigma3) / (sigma1 + sigma3), -1.0, 1.0)));
}

Measurements measure(const Particles& particles, const PeriodicCell& cell, const PairTable& pairs,
                     double kinetic_energy_J) {
  Measurements m;
  const std::size_t n = particles.size();
  m.stress_Pa = love_weber_stress(particles, cell, pairs);
  m.p_Pa = (m.stress_Pa.xx + m.stress_Pa.yy + m.stress_Pa.zz) / 3.0;
  m.sigma_axial_Pa = m.stress_Pa.zz;
  m.sigma_lateral_Pa = 0.5 * (m.stress_Pa.xx + m.stress_Pa.yy);
  m.q_Pa = m.sigma_axial_Pa - m.sigma_lateral_Pa;
  m.strain = cell.log_strain();
  m.eps_v = m.strain.x + m.strain.y + m.strain.z;
  m.porosity = 1.0 - particles.solid_volume() / cell.volume();
  m.kinetic_energy_J = kinetic_energy_J;

  std::vector<std::uint32_t> contacts_of(n, 0);
  double contact_force_sum = 0;
  std::size_t contacts = 0;
  for (std::size_t r = 0; r < pairs.size(); ++r) {
    if (!(pairs.flags[r] & kTouching)) continue;
    ++contacts;
    ++contacts_of[pairs.i[r]];
    ++contacts_of[pairs.j[r]];
    contact_force_sum += norm(pairs.force_on_j[r]);
  }
  m.contacts = contacts;
  m.coordination = n ? 2.0 * static_cast<double>(contacts) / static_cast<double>(n) : 0.0;
  // Mechanical coordination (Thornton): particles with 0 or 1 contact carry no load.
  std::size_t n0 = 0, n1 = 0;
  for (auto c : contacts_of) {
    n0 += c == 0;
    n1 += c == 1;
  }
  const double active = static_cast<double>(n - n0 - n1);
  m.mechanical_coordination = active > 0 ? (2.0 * contacts - n1) / active : 0.0;

  double resultant_sum = 0;
  for (std::size_t k = 0; k < n; ++k) resultant_sum += norm(particles.force[k]);
  m.unbalanced_force = (contacts > 0 && contact_force_sum > 0)
                           ? (resultant_sum / n) / (contact_force_sum / contacts)
                           : 1.0;

  double mass = 0;
  for (double v : particles.mass) mass += v;
  const double density = mass / particles.solid_volume();
  const double rate = std::abs(cell.velocity_gradient.z);
  m.inertia_number = m.p_Pa > 0 ? rate * particles.mean_diameter() * std::sqrt(density / m.p_Pa) : 0.0;
  return m;
}

}  // namespace grainfit
