#include "grainfit/timestep.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "grainfit/team_barrier.hpp"
#include "grainfit/worker_team.hpp"
#include "team_region.hpp"

namespace grainfit {
namespace {

// Below this many rows the bounds are summed on one thread.
constexpr std::size_t kMinRowsForThreads = 4096;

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

// Bounds on the largest eigenvalue of a symmetric 3×3: at least its largest diagonal term (a
// Rayleigh quotient), at most its largest Gershgorin row sum.
struct EigenBounds {
  double lower, upper;
};
inline EigenBounds eigen_bounds(const Sym3& a) {
  const double xy = std::abs(a.xy), xz = std::abs(a.xz), yz = std::abs(a.yz);
  return {std::max({a.xx, a.yy, a.zz}), std::max({a.xx + xy + xz, a.yy + xy + yz, a.zz + xz + yz})};
}

// The contactless estimate's pick (contactless_timestep); the one from contacts is in
// critical_timestep.
CriticalTimestep pick_largest(const Particles& particles, const std::vector<ParticleStiffness>& k) {
  CriticalTimestep out;
  out.from_contacts = false;
  // The first largest λ (eqs. 17-18) in particle order. The closed form (an acos and a cos)
  // runs only where a particle's upper bound reaches the largest lower bound of all: no other
  // particle can hold the largest λ. The margin, 1e-9 relative, is far above the rounding of
  // the bounds, so the particle and the value are those of evaluating every particle. (The
  // matrices here are diagonal, and the closed form returns their mean.)
  const std::size_t n = particles.size();
  std::vector<double> upper(n);
  double floor = 0;
  for (std::size_t b = 0; b < n; ++b) {
    const EigenBounds t = eigen_bounds(k[b].translation), r = eigen_bounds(k[b].rotation);
    const double im = particles.inv_mass[b], ij = particles.inv_inertia[b];
    floor = std::max(floor, std::max(t.lower * im, r.lower * ij));
    upper[b] = std::max(t.upper * im, r.upper * ij);
  }
  const double cut = floor * (1.0 - 1e-9);
  for (std::size_t b = 0; b < n; ++b) {
    if (upper[b] < cut) continue;  // NaN bounds are evaluated
    const double lt = largest_eigenvalue(k[b].translation) * particles.inv_mass[b];   // eq. 17
    const double lr = largest_eigenvalue(k[b].rotation) * particles.inv_inertia[b];   // eq. 18
    const double l = std::max(lt, lr);
    if (l > out.lambda_max) {
      out.lambda_max = l;
      out.particle = b;
      out.rotational = lr > lt;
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

namespace {

// A thread's per-particle bounds (1/s² times m or J), kept between calls of critical_timestep.
struct BoundScratch {
  std::vector<double> t, r;
};

BoundScratch& bound_scratch() {
  static thread_local BoundScratch scratch;
  return scratch;
}

}  // namespace

CriticalTimestep critical_timestep(const Particles& particles, const PeriodicCell& cell,
                                   const PairTable& pairs, const ContactModel& model,
                                   TimestepMethod method, bool threaded, WorkerTeam* workers) {
  // Bounds first, matrices for a few: summing both 3×3 matrices of every particle (a branch
  // vector, a square root and two divisions per contact, 24 sums into scattered particles) cost
  // more than a whole step (450 µs at N = 10,000). The scalar bounds below need neither the
  // positions nor the normals; the matrices are summed only for the particles whose bound
  // reaches a lower bound on λmax, a few dozen of 10,000.
  const std::size_t n = particles.size();
  const double* rad = particles.radius.data();
  const std::uint32_t* pi = pairs.i.data();
  const std::uint32_t* pj = pairs.j.data();
  const std::uint8_t* flags = pairs.flags.data();
  // Per particle, upper bounds on the largest eigenvalues of eqs. 12 and 16: each contact's
  // term (Kn − Ks) n⊗n + Ks I has the eigenvalues Kn and Ks, and (r²Ks + Kr)(I − n⊗n) + Ktw n⊗n
  // has r²Ks + Kr and Ktw, all ≥ 0 (ContactModel::validate), so the sums over contacts of the
  // larger ones bound the matrices'.
  //
  // On a team each thread sums a contiguous range of rows into bounds of its own, added up
  // after: a serial loop over the rows took 1 % of a two-thread step at N = 10,000 (240 µs
  // every 50 steps). The bounds' last bits then depend on the team, but nothing below does:
  // they only decide which particles are evaluated, with a margin far above their rounding.
  const std::size_t rows = pairs.size();
  const int team = !(threaded && rows >= kMinRowsForThreads) ? 1 : workers ? workers->size() : omp_get_max_threads();
  //
  // Each thread sums into bounds of its own kept between calls (bound_scratch): fresh vectors
  // of n doubles each call cost their pages' faults again, every 50 steps.
  BoundScratch& mine = bound_scratch();  // the caller's, thread 0's: the sums, used below
  mine.t.assign(n, 0.0);
  mine.r.assign(n, 0.0);
  std::vector<double>& bound_t = mine.t;
  std::vector<double>& bound_r = mine.r;
  std::vector<BoundScratch*> scratch_of(static_cast<std::size_t>(team), &mine);
  std::vector<std::size_t> contacts_of(static_cast<std::size_t>(team), 0);
  TeamBarrier barrier;  // the threads may be an OpenMP region's or a WorkerTeam's
  run_on_team(team > 1, workers, [&](int thread, int threads) {
    const std::size_t nt = static_cast<std::size_t>(threads);
    const std::size_t t = static_cast<std::size_t>(thread);
    if (t > 0) {
      BoundScratch& own = bound_scratch();
      own.t.assign(n, 0.0);
      own.r.assign(n, 0.0);
      scratch_of[t] = &own;
    }
    double* bt = scratch_of[t]->t.data();
    double* br = scratch_of[t]->r.data();
    std::size_t counted = 0;
    for (std::size_t r = rows * t / nt; r < rows * (t + 1) / nt; ++r) {
      if (!(flags[r] & kTouching)) continue;
      const std::uint32_t i = pi[r], j = pj[r];
      const double ri = rad[i], rj = rad[j];
      const ContactStiffness s = contact_stiffness(model, ri, rj);
      const double kt = method == TimestepMethod::kNormalOnly ? s.kn : std::max(s.kn, s.ks);
      bt[i] += kt;
      bt[j] += kt;
      if (method != TimestepMethod::kNormalOnly) {
        br[i] += std::max(ri * ri * s.ks + s.kr, s.ktw);
        br[j] += std::max(rj * rj * s.ks + s.kr, s.ktw);
      }
      ++counted;
    }
    contacts_of[t] = counted;
    if (nt > 1) {
      barrier.arrive_and_wait(threads);
      for (std::size_t b = n * t / nt; b < n * (t + 1) / nt; ++b)
        for (std::size_t u = 1; u < nt; ++u) {
          bound_t[b] += scratch_of[u]->t[b];
          bound_r[b] += scratch_of[u]->r[b];
        }
    }
  });
  std::size_t contacts = 0;
  for (const std::size_t c : contacts_of) contacts += c;
  if (contacts == 0) return contactless_timestep(particles, model, method);

  // Each particle's matrices summed over its rows in row order, as a loop over the rows adds
  // them, through the gather index (each particle's rows in increasing order). A table whose
  // index is missing (one put together by hand) gets one here.
  const PairTable* indexed = &pairs;
  PairTable own;
  if (pairs.particle_offset.size() != n + 1 || pairs.entry.size() != 2 * pairs.size()) {
    own = pairs;
    own.build_gather_index(n);
    indexed = &own;
  }
  const std::uint32_t* offset = indexed->particle_offset.data();
  const std::uint32_t* entry = indexed->entry.data();
  struct Largest {
    double translation, rotation;  // 1/s², eqs. 17 and 18
    double floor;                  // 1/s², a lower bound on both: the largest diagonal term over m or J
  };
  auto largest = [&](std::size_t b) {
    ParticleStiffness k;
    for (std::uint32_t e = offset[b]; e < offset[b + 1]; ++e) {
      const std::uint32_t r = entry[e] >> 1;
      if (!(flags[r] & kTouching)) continue;
      const Vec3 d = pairs.branch(r, particles.position.data(), cell.length);
      const Vec3 nrm = (1.0 / norm(d)) * d;
      add_contact(k, contact_stiffness(model, rad[pi[r]], rad[pj[r]]), nrm, rad[b], method);
    }
    const double im = particles.inv_mass[b], ij = particles.inv_inertia[b];
    return Largest{largest_eigenvalue(k.translation) * im, largest_eigenvalue(k.rotation) * ij,
                   std::max(eigen_bounds(k.translation).lower * im, eigen_bounds(k.rotation).lower * ij)};
  };

  // The first largest λ in particle order, as evaluating every particle gives: a particle is
  // evaluated where its bound reaches the largest lower bound (a diagonal term, a Rayleigh
  // quotient) of those evaluated so far, starting with the particle of the largest bound. The
  // lower bounds, not the λ found: the closed form's error grows to about 1e-8 relative where the
  // largest eigenvalue is double (two contacts, the plane normal to both), and a particle whose
  // bound is its λ must not fall below the cut. The margin, 1e-6 relative, is far above the
  // rounding of the bounds and sums (about 1e-15 relative). NaN bounds are evaluated; a NaN λ is
  // never the largest.
  std::vector<double>& bound = bound_t;  // reuses bound_t's storage: λ bound per particle, 1/s²
  std::size_t top = 0;
  for (std::size_t b = 0; b < n; ++b) {
    bound[b] = std::max(bound_t[b] * particles.inv_mass[b], bound_r[b] * particles.inv_inertia[b]);
    if (bound[b] > bound[top]) top = b;
  }
  double floor = largest(top).floor;
  CriticalTimestep out;
  out.from_contacts = true;
  for (std::size_t b = 0; b < n; ++b) {
    if (bound[b] < floor * (1.0 - 1e-6)) continue;
    const Largest l = largest(b);
    floor = std::max(floor, l.floor);
    const double lambda = std::max(l.translation, l.rotation);
    if (lambda > out.lambda_max) {
      out.lambda_max = lambda;
      out.particle = b;
      out.rotational = l.rotation > l.translation;
    }
  }
  out.dt_critical_s = out.lambda_max > 0 ? std::sqrt(2.0 / out.lambda_max) : 0.0;  // eq. 20
  return out;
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
  return pick_largest(particles, k);
}

}  // namespace grainfit
