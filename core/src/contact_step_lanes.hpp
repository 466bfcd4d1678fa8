#pragma once
// One step of one contact, or of eight in lanes, from the contact pass's inputs: the geometry
// of eq. 1, the relative motion with the affine part D·branch of the cell's deformation
// (velocities are fluctuations about it), eq. 5's constants, then the law (contact_law_lanes),
// and what the pass sums besides the forces. Products feeding sums are explicit FMAs, as in the
// law. Internal to core/src: the batch (contact_law_simd.cpp) loads and stores these from
// arrays, the pass's eight-row path (contact_rows_eight.hpp) from registers; the operations
// are the same.
#include "grainfit/contact_law.hpp"
#include "grainfit/contact_law_simd.hpp"

namespace grainfit {

/// A contact's inputs besides its history (see ContactBatch).
template <class L>
struct StepInput {
  using V = typename L::V;
  Vec3L<V> branch;          ///< m, x_j − x_i
  V ri, rj;                 ///< m
  Vec3L<V> motion;          ///< m/s, v_j − v_i
  Vec3L<V> spin_i, spin_j;  ///< rad/s
};

/// Its results besides the history (see ContactBatch).
template <class L>
struct StepResult {
  using V = typename L::V;
  LawForces<L> forces;
  typename L::M holds;  ///< false: the contact is lost
  V kn;                 ///< N/m
  Vec3L<V> normal2;     ///< m², (n_k·branch_k)² per axis
  V overlap_ratio;      ///< δn / min(R1, R2)
};

template <class L>
[[gnu::always_inline]] inline void contact_step_lanes(const ContactBatchSetup& c, const StepInput<L>& p, LawState<L>& s,
                                                      StepResult<L>& out) {
  using V = typename L::V;
  const Vec3L<V>& d = p.branch;
  const V ri = p.ri, rj = p.rj;
  const ContactStiffnessT<V> st = contact_stiffness<V>(*c.model, ri, rj);  // eq. 5
  const V rmin = L::select(L::lt(rj, ri), rj, ri);
  const V dist = L::sqrt(dot_l<L>(d, d));
  LawInput<L> in;
  in.kn = st.kn;
  in.ks = st.ks;
  in.kr = st.kr;
  in.ktw = st.ktw;
  in.roll_arm = st.roll_arm;
  in.twist_arm = st.twist_arm;
  in.adhesion = st.adhesion;
  in.normal = scale_l<L>(L::div(1.0, dist), d);
  in.overlap = L::sub(L::add(ri, rj), dist);  // δn = R1 + R2 − |d|, eq. 1
  in.arm_i = L::fnmadd(0.5, in.overlap, ri);   // R1 − δn/2
  in.arm_j = L::fnmadd(0.5, in.overlap, rj);
  const Vec3L<V>& wa = p.spin_i;
  const Vec3L<V>& wb = p.spin_j;
  // v_j − v_i + D·d − (arm_i·ω_i + arm_j·ω_j) × n: b's surface relative to a's at the contact point.
  const Vec3L<V> dv{L::fmadd(c.D.x, d.x, p.motion.x), L::fmadd(c.D.y, d.y, p.motion.y), L::fmadd(c.D.z, d.z, p.motion.z)};
  const Vec3L<V> ws{L::fmadd(in.arm_j, wb.x, L::mul(in.arm_i, wa.x)), L::fmadd(in.arm_j, wb.y, L::mul(in.arm_i, wa.y)),
                    L::fmadd(in.arm_j, wb.z, L::mul(in.arm_i, wa.z))};
  const Vec3L<V> wxn = cross_l<L>(ws, in.normal);
  in.contact_velocity = {L::sub(dv.x, wxn.x), L::sub(dv.y, wxn.y), L::sub(dv.z, wxn.z)};
  in.relative_spin = {L::sub(wb.x, wa.x), L::sub(wb.y, wa.y), L::sub(wb.z, wa.z)};
  in.mean_spin = scale_l<L>(0.5, Vec3L<V>{L::add(wa.x, wb.x), L::add(wa.y, wb.y), L::add(wa.z, wb.z)});

  const LawUniform u{c.dt, c.tan_phi, c.model->fragile_adhesion, c.rolling, c.twisting, c.twist_limited};
  out.holds = contact_law_lanes<L>(u, in, s, out.forces);
  out.kn = in.kn;
  const Vec3L<V> nd{L::mul(in.normal.x, d.x), L::mul(in.normal.y, d.y), L::mul(in.normal.z, d.z)};
  out.normal2 = {L::mul(nd.x, nd.x), L::mul(nd.y, nd.y), L::mul(nd.z, nd.z)};
  out.overlap_ratio = L::div(in.overlap, rmin);
}

}  // namespace grainfit
