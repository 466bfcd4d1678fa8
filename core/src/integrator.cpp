#include "grainfit/integrator.hpp"

#include <algorithm>
#include <cmath>

#include "grainfit/forces.hpp"

namespace grainfit {
namespace {

// Cundall local damping: each component of the force is reduced by damping·|F| against the
// direction of motion, F_k ← F_k·(1 − damping·sign(F_k·v_k)). Zero damping leaves F untouched.
// Written as F − damping·|F|·sign(v), branch-free.
inline double damp(double f, double v, double damping) {
  const double sign_v = static_cast<double>((v > 0.0) - (v < 0.0));
  return f - damping * std::abs(f) * sign_v;
}

}  // namespace

IntegrationResult integrate_particles(Particles& particles, const PairTable& pairs,
                                      const PeriodicCell& cell, double dt, double damping,
                                      const std::vector<Vec3>& position_at_build,
                                      const Vec3& length_at_build, bool threaded,
                                      const ForceWorkspace* summed_by) {
  const std::size_t n = particles.size();
  const std::size_t blocks = (n + kParticleBlock - 1) / kParticleBlock;
  std::vector<IntegrationResult> partial(blocks);
  const Vec3 factor = cell.affine_factor(dt);
  const Vec3 new_length = hadamard(cell.length, factor);
  const Vec3 ratio{new_length.x / length_at_build.x, new_length.y / length_at_build.y,
                   new_length.z / length_at_build.z};
  const std::uint32_t* offset = pairs.particle_offset.data();
  const std::uint32_t* entry = pairs.entry.data();
  const Vec3* fj = pairs.force_on_j.data();
  const Vec3* tq = pairs.torque.data();
  Vec3* x = particles.position.data();
  Vec3* v = particles.velocity.data();
  Vec3* w = particles.angular_velocity.data();
  const bool damped = damping > 0.0;
  const bool gather_all = summed_by == nullptr;
  const std::uint8_t* summed = gather_all || summed_by->summed.empty() ? nullptr : summed_by->summed.data();

#pragma omp parallel for schedule(static) if (threaded && blocks > 1)
  for (std::size_t b = 0; b < blocks; ++b) {
    IntegrationResult acc;
    const std::size_t end = std::min(n, (b + 1) * kParticleBlock);
    for (std::size_t k = b * kParticleBlock; k < end; ++k) {
      // Gather in row order; ±1 multiplications are exact, so the sum is the one a serial
      // scatter over rows would give.
      // (The contact pass may have summed them already, in the same order: forces.hpp.)
      Vec3 F, T;
      if (gather_all || (summed && !summed[k])) {
        F = {};
        T = {};
        for (std::uint32_t e = offset[k]; e < offset[k + 1]; ++e) {
          const std::uint32_t code = entry[e];
          const double sign = static_cast<double>(static_cast<int>(code & 1u) * 2 - 1);
          F += sign * fj[code >> 1];
          T += tq[code];
        }
        particles.force[k] = F;
        particles.torque[k] = T;
      } else {
        F = particles.force[k];
        T = particles.torque[k];
      }
      const double im = particles.inv_mass[k], ij = particles.inv_inertia[k];
      if (damped) {
        // Velocity at t estimated as v(t − dt/2) + a·dt/2.
        for (int c = 0; c < 3; ++c) {
          F[c] = damp(F[c], v[k][c] + 0.5 * dt * F[c] * im, damping);
          T[c] = damp(T[c], w[k][c] + 0.5 * dt * T[c] * ij, damping);
        }
      }
      const Vec3 vk = v[k] + (dt * im) * F;  // leapfrog: v(t + dt/2)
      const Vec3 wk = w[k] + (dt * ij) * T;
      v[k] = vk;
      w[k] = wk;
      const Vec3 xk = hadamard(x[k] + dt * vk, factor);  // x(t + dt), carried with the cell
      x[k] = xk;
      const Vec3 disp = xk - hadamard(position_at_build[k], ratio);
      acc.max_displacement2 = std::max(acc.max_displacement2, norm2(disp));
      const double v2 = norm2(vk);
      acc.max_speed2 = std::max(acc.max_speed2, v2);
      acc.kinetic_energy += 0.5 * (particles.mass[k] * v2 + norm2(wk) / ij);
    }
    partial[b] = acc;
  }
  IntegrationResult total;
  for (const IntegrationResult& p : partial) {
    total.kinetic_energy += p.kinetic_energy;
    total.max_speed2 = std::max(total.max_speed2, p.max_speed2);
    total.max_displacement2 = std::max(total.max_displacement2, p.max_displacement2);
  }
  return total;
}

}  // namespace grainfit
