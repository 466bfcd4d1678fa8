#pragma once
// Critical time step of the explicit scheme, eq. 20 of the paper's appendix: per particle the
// translational stiffness Σ[(Kn−Ks) n⊗n + Ks I] (eq. 12) and the rotational one
// Σ[r²Ks(I−n⊗n) + Ktw n⊗n + Kr(I−n⊗n)] (eq. 16), their largest eigenvalues over m and J,
// λmax = max over particles, and Δt_crit = sqrt(2/λmax) (eq. 20 holds the factor 2 of eq. 19).
#include <cstddef>

#include "grainfit/cell.hpp"
#include "grainfit/contacts.hpp"
#include "grainfit/material.hpp"
#include "grainfit/particles.hpp"

namespace grainfit {

class WorkerTeam;

enum class TimestepMethod {
  kEq20,        ///< the paper's bound, translation and rotation (default)
  kNormalOnly,  ///< classical estimate from Kn alone (translation, Σ Kn n⊗n): unsafe when αs, αr are large
};

struct CriticalTimestep {
  double lambda_max = 0;       ///< 1/s², largest per-particle eigenvalue (eq. 17-18)
  double dt_critical_s = 0;    ///< s, sqrt(2/λmax) (eq. 20)
  std::size_t particle = 0;    ///< the particle that sets it
  bool rotational = false;     ///< set by the rotational mode (eq. 18) rather than translation
  bool from_contacts = false;  ///< false: no contact yet, estimate for 12 contacts per sphere
};

/// Largest eigenvalue of a symmetric 3×3 matrix (closed form).
double largest_eigenvalue(const Sym3& a);

/// Eq. 20's critical time step of the packing: the largest λ of eqs. 17-18 over the particles,
/// from each one's stiffness (eqs. 12 and 16) summed over its contacts. `threaded`: on a team
/// above a few thousand rows, `workers` if given, else an OpenMP region; the result is the same
/// either way.
CriticalTimestep critical_timestep(const Particles& particles, const PeriodicCell& cell,
                                   const PairTable& pairs, const ContactModel& model,
                                   TimestepMethod method = TimestepMethod::kEq20, bool threaded = false,
                                   WorkerTeam* workers = nullptr);

/// The estimate used before contacts exist: each sphere with 12 isotropic contacts with a
/// sphere of its own size (the most a monodisperse packing can have).
CriticalTimestep contactless_timestep(const Particles& particles, const ContactModel& model,
                                      TimestepMethod method = TimestepMethod::kEq20);

}  // namespace grainfit
