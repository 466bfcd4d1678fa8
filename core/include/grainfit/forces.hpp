#pragma once
// The contact pass: for every row of the pair table, the geometry across the periodic
// boundary, the relative motion with the affine part D·branch, then the contact law. Each
// row's forces are stored in the table; particles gather them afterwards (integrator), so the
// pass has no write conflicts and every sum has a fixed order.
#include "grainfit/cell.hpp"
#include "grainfit/contacts.hpp"
#include "grainfit/material.hpp"
#include "grainfit/particles.hpp"

namespace grainfit {

struct ForcePassResult {
  Sym3 stress_sum;          ///< N·m, Σ F⊗branch over contacts (÷V: Love-Weber, compression +)
  Vec3 stiffness_sum;       ///< N·m, Σ Kn·(n_k·branch_k)² per axis: the servo's stiffness estimate
  double max_overlap_ratio = 0;  ///< max δn / min(R1, R2)
  std::size_t touching = 0; ///< contacts after the pass
  std::size_t lost = 0;     ///< contacts lost in the pass
};

/// `adhesion_on`: contacts that form now are adhesive (eq. 6-8 during compaction).
/// `threaded`: run the rows on the OpenMP team (the result is the same either way).
ForcePassResult compute_contact_forces(const ContactModel& model, bool adhesion_on,
                                       const Particles& particles, const PeriodicCell& cell,
                                       double dt, PairTable& pairs, bool threaded = true);

/// Rows are reduced in blocks of this size, blocks in order: the result is the same for
/// every thread count.
inline constexpr std::size_t kReductionBlock = 2048;
/// Particles per block of the integrator's reductions.
inline constexpr std::size_t kParticleBlock = 512;

}  // namespace grainfit
