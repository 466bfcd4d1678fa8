#pragma once
// What the contact pass (forces.cpp) shares between its row paths: the pass's inputs, where a
// pass writes its results, and one row's staging into the law's batch and write-back from it.
// Internal to core/src, included by forces.cpp only. The row functions are always inlined into
// the pass's block loop, as they were when they lived in forces.cpp: with external linkage GCC
// kept them out of line, and the pass was 4 % slower.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "grainfit/contact_law_simd.hpp"
#include "grainfit/contacts.hpp"
#include "grainfit/forces.hpp"
#include "grainfit/material.hpp"

namespace grainfit::contact_pass {

// a·b + c. Where the target has FMA, one rounding, written out: GCC contracts a·b + c into an
// FMA when it sees fit (C++ allows it), and in these running sums it fused in some inlined
// copies of the loop and not in others, which changed the last bits of the stress (and, through
// the servo, the trajectory). These are the FMAs the pass has always had. Without FMA (portable
// build) nothing is contracted, and neither is this.
inline double fmadd(double a, double b, double c) {
#ifdef __FMA__
  return std::fma(a, b, c);
#else
  return a * b + c;
#endif
}

// What every row of one pass shares.
struct Pass {
  const ContactModel* model;
  const Vec3* x;
  const Vec3* v;
  const Vec3* w;
  const double* rad;
  Vec3 L;
  ContactBatchSetup law;
  bool twisting;
  std::uint8_t new_flags;
};

// Where a pass writes its results: the table, and (F non-null) the resultants of the particles
// whose `adders` bits include `thread_bit` (null: all of them).
struct Commit {
  PairTable& pairs;
  const std::uint8_t* adders;
  std::uint8_t thread_bit;
  Vec3* F;
  Vec3* T;
  /// Particles from `staged_from` on are summed into staged_F/staged_T, indexed from there
  /// (StagedSums: the first of two threads, for the second's particles); none by default.
  std::uint32_t staged_from = UINT32_MAX;
  Vec3* staged_F = nullptr;
  Vec3* staged_T = nullptr;
  /// Where particle k's resultant is summed: (force array, torque array, index into them).
  struct Target {
    Vec3* F;
    Vec3* T;
    std::uint32_t k;
  };
  /// kStaged false: always (F, T, k), the one-thread pass's code.
  template <bool kStaged>
  Target target(std::uint32_t k) const {
    if constexpr (!kStaged) return {F, T, k};
    const bool staged = k >= staged_from;  // selects, no branch: the rows mix both near the wrap
    return {staged ? staged_F : F, staged ? staged_T : T, staged ? k - staged_from : k};
  }
  /// Whether the integrator's gather reads the row of (i, j), hence needs its torques in the
  /// table: every row without resultants here, else the rows of a particle not summed here.
  /// (The forces stay in every row: measure() reads them.)
  bool gathered(std::uint32_t i, std::uint32_t j) const { return !F || !(sums(i) && sums(j)); }
  /// Whether this pass sums particle k's resultant (the others are left to the gather).
  bool sums(std::uint32_t k) const { return !adders || (adders[k] & thread_bit); }
};

// Row r's inputs into contact k of the batch: radii, relative velocity, spins, history (zero
// for a new contact) and whether it is adhesive.
[[gnu::always_inline]] inline void stage_one(const Pass& c, const PairTable& pairs, std::size_t r, ContactBatch& batch, std::size_t k) {
  const std::uint32_t i = pairs.i[r], j = pairs.j[r];
  const Vec3* v = c.v;
  const Vec3* w = c.w;
  batch.ri[k] = c.rad[i];
  batch.rj[k] = c.rad[j];
  batch.dvx[k] = v[j].x - v[i].x;
  batch.dvy[k] = v[j].y - v[i].y;
  batch.dvz[k] = v[j].z - v[i].z;
  batch.wix[k] = w[i].x;
  batch.wiy[k] = w[i].y;
  batch.wiz[k] = w[i].z;
  batch.wjx[k] = w[j].x;
  batch.wjy[k] = w[j].y;
  batch.wjz[k] = w[j].z;
  std::uint8_t flags = pairs.flags[r];
  Vec3 fs{}, mr{};
  double mt = 0.0;
  if (flags & kTouching) {
    fs = pairs.shear_force[r];
    mr = pairs.rolling_moment[r];
    if (c.twisting) mt = pairs.twisting_moment[r];
  } else {
    flags = c.new_flags;  // a new contact: adhesive if adhesion is on now (§3.3)
  }
  batch.fsx[k] = fs.x;
  batch.fsy[k] = fs.y;
  batch.fsz[k] = fs.z;
  batch.mrx[k] = mr.x;
  batch.mry[k] = mr.y;
  batch.mrz[k] = mr.z;
  batch.mt[k] = mt;
  ContactBatch::set_bit(batch.adhesive, k, flags & kAdhesive);
}

// Contact k of the batch back into row r: history (or the row reset if the contact is lost),
// per-row results, the resultants (the gather's terms in its order: sign·force with sign ±1,
// exact, then the torque), and the sums Σ F⊗branch (symmetric part) and Σ Kn (n_k·branch_k)²,
// each product-sum written out with its FMAs (see fmadd).
// kStaged: as step_eight's (contact_rows_eight.hpp).
template <bool kStaged>
[[gnu::always_inline]] inline void commit_one(const Pass& c, const Commit& out, std::size_t r, const ContactBatch& batch, std::size_t k,
                       ForcePassResult& sum) {
  PairTable& pairs = out.pairs;
  if (!batch.bit(batch.holds, k)) {
    pairs.reset_row(r);
    ++sum.lost;
    return;
  }
  const std::uint32_t i = pairs.i[r], j = pairs.j[r];
  pairs.flags[r] = static_cast<std::uint8_t>(batch.bit(batch.adhesive, k) ? (kTouching | kAdhesive) : kTouching);
  pairs.shear_force[r] = {batch.fsx[k], batch.fsy[k], batch.fsz[k]};
  pairs.rolling_moment[r] = {batch.mrx[k], batch.mry[k], batch.mrz[k]};
  if (c.twisting) pairs.twisting_moment[r] = batch.mt[k];
  const Vec3 Fj{batch.fx[k], batch.fy[k], batch.fz[k]};
  const Vec3 Ti{batch.tix[k], batch.tiy[k], batch.tiz[k]};
  const Vec3 Tj{batch.tjx[k], batch.tjy[k], batch.tjz[k]};
  pairs.force_on_j[r] = Fj;
  if (out.gathered(i, j)) {
    pairs.torque[2 * r] = Ti;
    pairs.torque[2 * r + 1] = Tj;
  }
  if (out.F) {
    if (out.sums(i)) {
      const Commit::Target to = out.target<kStaged>(i);
      to.F[to.k] += -1.0 * Fj;
      to.T[to.k] += Ti;
    }
    if (out.sums(j)) {
      const Commit::Target to = out.target<kStaged>(j);
      to.F[to.k] += 1.0 * Fj;
      to.T[to.k] += Tj;
    }
  }
  const Vec3 d{batch.bx[k], batch.by[k], batch.bz[k]};
  sum.stress_sum.xx = fmadd(Fj.x, d.x, sum.stress_sum.xx);
  sum.stress_sum.yy = fmadd(Fj.y, d.y, sum.stress_sum.yy);
  sum.stress_sum.zz = fmadd(Fj.z, d.z, sum.stress_sum.zz);
  sum.stress_sum.yz = fmadd(0.5, fmadd(Fj.y, d.z, Fj.z * d.y), sum.stress_sum.yz);
  sum.stress_sum.xz = fmadd(0.5, fmadd(Fj.x, d.z, Fj.z * d.x), sum.stress_sum.xz);
  sum.stress_sum.xy = fmadd(0.5, fmadd(Fj.x, d.y, Fj.y * d.x), sum.stress_sum.xy);
  const double kn = batch.kn[k];
  sum.stiffness_sum.x = fmadd(kn, batch.nd2x[k], sum.stiffness_sum.x);
  sum.stiffness_sum.y = fmadd(kn, batch.nd2y[k], sum.stiffness_sum.y);
  sum.stiffness_sum.z = fmadd(kn, batch.nd2z[k], sum.stiffness_sum.z);
  sum.max_overlap_ratio = std::max(sum.max_overlap_ratio, batch.overlap_ratio[k]);
  ++sum.touching;
}

}  // namespace grainfit::contact_pass
