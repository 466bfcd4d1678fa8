#include "grainfit/timestep.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace grainfit {
namespace {

// a·n⊗n added to a symmetric tensor.
inline void add_nn(Sym3& t, double a, const Vec3& n) {
  t.xx += a * n.x * n.x;
  t.yy += a * n.y * n.y;
  t.zz += a * n.z * n.z;
  t.yz += a * n.y * n.z;
  t.xz += a * n.x * n.z;
  t.xy += a * n.x * n.y;
}
inline void add_identity(Sym3& t, double a) {
  t.xx += a;
  t.yy += a;
  t.zz += a;
}

struct ParticleStiffness {
  Sym3 translation;  // N/m, eq. 12
  Sym3 rotation;     // N·m/rad, eq. 16
};

// One contact's contribution to one of its particles (radius r), eqs. 12 and 16.
inline void add_contact(ParticleStiffness& k, const ContactStiffness& s, const Vec3& n, double r,
                        TimestepMethod method) {
  if (method == TimestepMethod::kNormalOnly) {
    add_nn(k.translation, s.kn, n);
    return;
  }
  add_nn(k.translation, s.kn - s.ks, n);  // (Kn − Ks) n⊗n + Ks I
  add_identity(k.translation, s.ks);
  const double tangential = r * r * s.ks + s.kr;  // (r²Ks + Kr)(I − n⊗n) + Ktw n⊗n
  add_identity(k.rotation, tangential);
  add_nn(k.rotation, s.ktw - tangential, n);
}

CriticalTimestep pick_largest(const Particles& particles, const std::vector<ParticleStiffness>& k,
                              bool from_contacts, bool threaded = false) {
  CriticalTimestep out;
  out.from_contacts = from_contacts;
  // The eigenvalues (closed form, an acos and a cos each) per particle, possibly on the team;
  // then the first largest in particle order, as a serial loop finds it.
  const std::size_t n = particles.size();
  std::vector<double> lt(n), lr(n);
#pragma omp parallel for schedule(static) if (threaded && n >= 4096)
  for (std::size_t b = 0; b < n; ++b) {
    lt[b] = largest_eigenvalue(k[b].translation) * particles.inv_mass[b];   // eq. 17
    lr[b] = largest_eigenvalue(k[b].rotation) * particles.inv_inertia[b];   // eq. 18
  }
  for (std::size_t b = 0; b < n; ++b) {
    const double l = std::max(lt[b], lr[b]);
    if (l > out.lambda_max) {
      out.lambda_max = l;
      out.particle = b;
      out.rotational = lr[b] > lt[b];
    }
  }
  out.dt_critical_s = out.lambda_max > 0 ? std::sqrt(2.0 / out.lambda_max) : 0.0;  // eq. 20
  return out;
}

}  // namespace

double largest_eigenvalue(const Sym3& a) {
  // Closed form for symmetric 3×3 (trigonometric solution of the characteristic cubic).
  const double p1 = a.xy * a.xy + a.xz * a.xz + a.yz * a.yz;
  const double q = (a.xx + a.yy + a.zz) / 3.0;
  const double dx = a.xx - q, dy = a.yy - q, dz = a.zz - q;
  const double p2 = dx * dx + dy * dy + dz * dz + 2.0 * p1;
  if (p2 <= 1e-30 * q * q || p2 == 0.0) return q;
  const double p = std::sqrt(p2 / 6.0);
  // det(B)/2 with B = (A − qI)/p
  const double bxx = dx / p, byy = dy / p, bzz = dz / p, bxy = a.xy / p, bxz = a.xz / p, byz = a.yz / p;
  const double det = bxx * (byy * bzz - byz * byz) - bxy * (bxy * bzz - byz * bxz) + bxz * (bxy * byz - byy * bxz);
  const double r = std::clamp(det / 2.0, -1.0, 1.0);
  const double phi = std::acos(r) / 3.0;
  return q + 2.0 * p * std::cos(phi);
}

CriticalTimestep critical_timestep(const Particles& particles, const PeriodicCell& cell,
                                   const PairTable& pairs, const ContactModel& model,
                                   TimestepMethod method, bool threaded) {
  std::vector<ParticleStiffness> k(particles.size());
  std::size_t contacts = 0;
  for (std::size_t r = 0; r < pairs.size(); ++r) {
    if (!(pairs.flags[r] & kTouching)) continue;
    const std::uint32_t i = pairs.i[r], j = pairs.j[r];
    const Vec3 d = pairs.branch(r, particles.position.data(), cell.length);
    const Vec3 n = (1.0 / norm(d)) * d;
    const ContactStiffness s = contact_stiffness(model, particles.radius[i], particles.radius[j]);
    add_contact(k[i], s, n, particles.radius[i], method);
    add_contact(k[j], s, n, particles.radius[j], method);
    ++contacts;
  }
  if (contacts == 0) return contactless_timestep(particles, model, method);
  return pick_largest(particles, k, true, threaded);
}

CriticalTimestep contactless_timestep(const Particles& particles, const ContactModel& model,
                                      TimestepMethod method) {
  // 12 contacts spread isotropically: Σ n⊗n = 4 I; use the 6 ± axis directions twice.
  std::vector<ParticleStiffness> k(particles.size());
  const Vec3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (std::size_t b = 0; b < particles.size(); ++b) {
    const double r = particles.radius[b];
    const ContactStiffness s = contact_stiffness(model, r, r);
    for (const Vec3& n : axes)
      for (int rep = 0; rep < 4; ++rep) add_contact(k[b], s, n, r, method);
  }
  return pick_largest(particles, k, false);
}

}  // namespace grainfit
