#pragma once
// The contact law on a batch of contacts in structure-of-arrays form, eight contacts at a time
// with AVX-512 where the build has it (one at a time otherwise and for the last count % 8).
// Both paths run contact_step_lanes (core/src/contact_step_lanes.hpp, around contact_law_lanes
// of contact_law.hpp) with the same operations, so a contact gives the same bits whichever
// path takes it (tests/core/test_contact_law_simd.cpp). The contact pass (forces.cpp) copies
// into a batch the touching rows left over from its groups of eight (every row in builds
// without AVX-512), and runs the groups of eight on the same contact_step_lanes in registers
// (tests/core/test_pass_rows.cpp). Defined in core/src/contact_law_simd.cpp.
#include <cstddef>
#include <cstdint>

#include "grainfit/material.hpp"
#include "grainfit/vec3.hpp"

namespace grainfit {

/// Inputs (history in, updated in place) and results of up to kCapacity contacts. Masks hold
/// one bit per contact, contact k at bit k % 8 of byte k / 8.
struct ContactBatch {
  static constexpr std::size_t kCapacity = 64;  // about 16 KB: stays in L1 with the rows' data
  // Geometry: the branch x_j − x_i (m) of each contact, in caller-owned arrays.
  const double* bx = nullptr;
  const double* by = nullptr;
  const double* bz = nullptr;
  alignas(64) double ri[kCapacity], rj[kCapacity];            ///< m, radii of i and j
  alignas(64) double dvx[kCapacity], dvy[kCapacity], dvz[kCapacity];  ///< m/s, v_j − v_i
  alignas(64) double wix[kCapacity], wiy[kCapacity], wiz[kCapacity];  ///< rad/s, ω_i
  alignas(64) double wjx[kCapacity], wjy[kCapacity], wjz[kCapacity];  ///< rad/s, ω_j
  // History (eqs. 2-3, appendix): read, then overwritten with the new values.
  alignas(64) double fsx[kCapacity], fsy[kCapacity], fsz[kCapacity];  ///< N, Fs
  alignas(64) double mrx[kCapacity], mry[kCapacity], mrz[kCapacity];  ///< N·m, Mr on j
  alignas(64) double mt[kCapacity];                                   ///< N·m, twisting, on j
  alignas(8) std::uint8_t adhesive[kCapacity / 8];  ///< in and out: the contact is adhesive
  // Results.
  alignas(8) std::uint8_t holds[kCapacity / 8];     ///< 0: the contact is lost (drop its history)
  alignas(64) double fx[kCapacity], fy[kCapacity], fz[kCapacity];        ///< N, force on j
  alignas(64) double tix[kCapacity], tiy[kCapacity], tiz[kCapacity];     ///< N·m, torque on i
  alignas(64) double tjx[kCapacity], tjy[kCapacity], tjz[kCapacity];     ///< N·m, torque on j
  alignas(64) double kn[kCapacity];                                      ///< N/m, eq. 5
  /// m², (n_k·branch_k)² per axis, for the servo's stiffness estimate Σ Kn (n_k·branch_k)².
  alignas(64) double nd2x[kCapacity], nd2y[kCapacity], nd2z[kCapacity];
  alignas(64) double overlap_ratio[kCapacity];  ///< δn / min(R1, R2)

  bool bit(const std::uint8_t* mask, std::size_t k) const { return (mask[k >> 3] >> (k & 7)) & 1u; }
  static void set_bit(std::uint8_t* mask, std::size_t k, bool on) {
    const auto b = static_cast<std::uint8_t>(1u << (k & 7));
    mask[k >> 3] = static_cast<std::uint8_t>(on ? (mask[k >> 3] | b) : (mask[k >> 3] & ~b));
  }
};

/// What the contacts of one pass share.
struct ContactBatchSetup {
  const ContactModel* model = nullptr;
  Vec3 D;           ///< 1/s, the cell's velocity gradient (diagonal): affine velocity D·branch
  double dt = 0;    ///< s
  double tan_phi = 0;
  bool rolling = false, twisting = false, twist_limited = false;
};
ContactBatchSetup make_batch_setup(const ContactModel& model, const Vec3& D, double dt);

/// Runs the law on contacts [0, count): eight at a time where the build has AVX-512F and VL,
/// the rest (and everything in other builds) one at a time.
void contact_law_batch(const ContactBatchSetup& c, ContactBatch& b, std::size_t count);
/// The same, one contact at a time only (the reference the eight-wide path must reproduce).
void contact_law_batch_scalar(const ContactBatchSetup& c, ContactBatch& b, std::size_t count);
/// Whether contact_law_batch runs eight wide in this build.
bool contact_law_batch_is_vectorised();

}  // namespace grainfit
