#pragma once
// The paper's contact law (eqs. 1-8, appendix for twisting) as pure functions of the contact's
// parameters, its current geometry and relative motion, and its stored history. Nothing here
// knows about particles, cells or threads, so the two-sphere tests exercise exactly the code
// the simulation runs. A pair is (i, j) throughout the core, as in the pair table (i < j): the
// normal points from i to j, forces are "on j" (i gets the opposite), and the paper's R1, R2 are
// the radii of i and j.
#include <algorithm>
#include <cmath>

#include "grainfit/vec3.hpp"

namespace grainfit {

/// Per-contact constants (from ContactModel and the two radii, see contact_stiffness()).
struct ContactLawParams {
  double kn = 0;         ///< N/m, eq. 5
  double ks = 0;         ///< N/m, eq. 5
  double kr = 0;         ///< N·m/rad, eq. 5; 0 = no rolling resistance
  double ktw = 0;        ///< N·m/rad, appendix; 0 = no twisting resistance
  double tan_phi = 0;    ///< tan φc, eq. 2
  double roll_arm = 0;   ///< m, ηr·min(R1,R2), eq. 3
  double twist_arm = -1; ///< m, ηtw·min(R1,R2); negative: elastic twisting
  double adhesion = 0;   ///< N, FnA = FsA = σA·min(R1,R2)², eq. 6 (used only on adhesive contacts)
  bool fragile = true;   ///< adhesion is lost when the adhesive contact slides
};

/// Where the two spheres are now. Sphere i is at the origin of the normal.
struct ContactGeometry {
  Vec3 normal;        ///< unit vector from centre i to centre j
  double overlap = 0; ///< m, δn = R1 + R2 − |x2 − x1| (negative when apart, eq. 1)
  double arm_i = 0;    ///< m, centre i to the contact point (R1 − δn/2)
  double arm_j = 0;    ///< m, centre j to the contact point (R2 − δn/2)
};

/// How sphere j moves relative to sphere i over the step.
struct RelativeMotion {
  Vec3 contact_velocity;  ///< m/s, velocity of j's surface relative to i's at the contact point
  Vec3 relative_spin;     ///< rad/s, ω2 − ω1 (eq. 4)
  Vec3 mean_spin;         ///< rad/s, (ω1 + ω2)/2: the rigid rotation carried by the contact frame
};

/// What a contact remembers between steps (incremental law).
struct ContactState {
  Vec3 shear_force;             ///< N, Fs (eq. 2), in the tangent plane
  Vec3 rolling_moment;          ///< N·m, Mr (eq. 3), in the tangent plane, acting on sphere j
  double twisting_moment = 0;   ///< N·m, along the normal, acting on sphere j
  bool adhesive = false;        ///< the contact resists tension up to FnA (eqs. 6-8)
};

/// Forces and moments the contact applies this step.
struct ContactForces {
  Vec3 force_on_j;   ///< N; sphere i receives the opposite
  Vec3 torque_on_i;  ///< N·m about centre i
  Vec3 torque_on_j;  ///< N·m about centre j
  double normal_force = 0;  ///< N, Fn (compression positive)
};

// ---------------------------------------------------------------------------------------------
// The law is written once, over a "lane" type L: L::V holds one contact (ScalarLanes, V = double)
// or eight (the AVX-512 lanes of forces.cpp), L::M the matching yes/no per contact, and every
// branch of eqs. 1-8 is a mask and a select. Each product that feeds a sum is an explicit FMA
// (L::fmadd & co.) and no other product feeds a sum (one passes L::opaque), so the compiler has
// nothing left to contract
// (C++ lets GCC fuse a·b + c wherever it sees fit, and it fuses differently in different
// copies): one contact gives the same bits in every lane type, and the scalar path, the eight-wide
// path and the two-sphere tests (apply_contact_law below) run the same operations.

/// One lane per contact; component-wise Vec3.
template <class V>
struct Vec3L {
  V x, y, z;
};

/// One contact at a time. Without FMA hardware (portable build) nothing is fused at all.
struct ScalarLanes {
  using V = double;
  using M = bool;
  static V add(V a, V b) { return a + b; }
  static V sub(V a, V b) { return a - b; }
  static V mul(V a, V b) { return a * b; }
  static V div(V a, V b) { return a / b; }
  static V sqrt(V a) { return std::sqrt(a); }
  static V abs(V a) { return std::abs(a); }
  static V neg(V a) { return -a; }
  /// The value, hidden from the optimiser: a product passed through here is never fused.
  static V opaque(V a) {
#if defined(__x86_64__) || defined(__i386__)
    asm("" : "+x"(a));
#endif
    return a;
  }
#ifdef __FMA__
  static V fmadd(V a, V b, V c) { return std::fma(a, b, c); }     // a·b + c
  static V fmsub(V a, V b, V c) { return std::fma(a, b, -c); }    // a·b − c
  static V fnmadd(V a, V b, V c) { return std::fma(-a, b, c); }   // c − a·b
  static V fnmsub(V a, V b, V c) { return std::fma(-a, b, -c); }  // −a·b − c
#else
  static V fmadd(V a, V b, V c) { return a * b + c; }
  static V fmsub(V a, V b, V c) { return a * b - c; }
  static V fnmadd(V a, V b, V c) { return c - a * b; }
  static V fnmsub(V a, V b, V c) { return -(a * b) - c; }
#endif
  static M lt(V a, V b) { return a < b; }  // ordered compares: false for NaN
  static M gt(V a, V b) { return a > b; }
  static M ge(V a, V b) { return a >= b; }
  static M eq(V a, V b) { return a == b; }
  static M land(M a, M b) { return a && b; }
  static M lor(M a, M b) { return a || b; }
  static M landnot(M a, M b) { return a && !b; }  // a and not b
  static M lnot(M a) { return !a; }
  static M none() { return false; }
  static V select(M m, V a, V b) { return m ? a : b; }
};

template <class L>
[[gnu::always_inline]] inline typename L::V dot_l(const Vec3L<typename L::V>& a, const Vec3L<typename L::V>& b) {
  return L::fmadd(a.z, b.z, L::fmadd(a.x, b.x, L::mul(a.y, b.y)));  // GCC's contraction of a·b before
}

template <class L>
[[gnu::always_inline]] inline Vec3L<typename L::V> cross_l(const Vec3L<typename L::V>& a, const Vec3L<typename L::V>& b) {
  return {L::fmsub(a.y, b.z, L::mul(a.z, b.y)), L::fmsub(a.z, b.x, L::mul(a.x, b.z)),
          L::fmsub(a.x, b.y, L::mul(a.y, b.x))};
}

/// s·v + c
template <class L>
[[gnu::always_inline]] inline Vec3L<typename L::V> fmadd_l(typename L::V s, const Vec3L<typename L::V>& v,
                                                           const Vec3L<typename L::V>& c) {
  return {L::fmadd(s, v.x, c.x), L::fmadd(s, v.y, c.y), L::fmadd(s, v.z, c.z)};
}

/// c − s·v
template <class L>
[[gnu::always_inline]] inline Vec3L<typename L::V> fnmadd_l(typename L::V s, const Vec3L<typename L::V>& v,
                                                            const Vec3L<typename L::V>& c) {
  return {L::fnmadd(s, v.x, c.x), L::fnmadd(s, v.y, c.y), L::fnmadd(s, v.z, c.z)};
}

template <class L>
[[gnu::always_inline]] inline Vec3L<typename L::V> scale_l(typename L::V s, const Vec3L<typename L::V>& v) {
  return {L::mul(s, v.x), L::mul(s, v.y), L::mul(s, v.z)};
}

template <class L>
[[gnu::always_inline]] inline Vec3L<typename L::V> select_l(typename L::M m, const Vec3L<typename L::V>& a,
                                                            const Vec3L<typename L::V>& b) {
  return {L::select(m, a.x, b.x), L::select(m, a.y, b.y), L::select(m, a.z, b.z)};
}

/// Tangential part of a vector (eq. 4): v − (v·n) n.
template <class L>
[[gnu::always_inline]] inline Vec3L<typename L::V> tangential_l(const Vec3L<typename L::V>& v, const Vec3L<typename L::V>& n) {
  return fnmadd_l<L>(dot_l<L>(v, n), n, v);
}

/// Carries a stored tangential vector into the new tangent plane: it turns with the normal
/// (tilt) and with the pair's mean spin about the normal (twist), and keeps its magnitude, so
/// that a rigid rotation of a loaded pair changes neither |Fs| nor |Mr|.
/// Projection shrinks the magnitude by sqrt(1 − x), x = (v·n)²/|v|², and the first-order twist
/// grows it by sqrt(1 + a²); both are restored with their series to third order, exact to
/// round-off for the small per-step angles of a stable run (x, a² ~ 1e-10), at one division.
/// A zero vector stays as it is.
template <class L>
[[gnu::always_inline]] inline Vec3L<typename L::V> carry_into_tangent_plane_l(const Vec3L<typename L::V>& v0,
                                                                              const Vec3L<typename L::V>& n,
                                                                              typename L::V twist_angle) {
  using V = typename L::V;
  const V magnitude2 = dot_l<L>(v0, v0);
  const V vn = dot_l<L>(v0, n);
  Vec3L<V> v = fnmadd_l<L>(vn, n, v0);               // tilt: project on the new plane
  v = fmadd_l<L>(twist_angle, cross_l<L>(n, v), v);  // twist: rotate about n by ω̄·n·Δt (first order)
  const V x = L::div(L::mul(vn, vn), magnitude2);
  const V a2 = L::mul(twist_angle, twist_angle);
  const V grow = L::fmadd(x, L::fmadd(x, L::fmadd(x, 0.3125, 0.375), 0.5), 1.0);          // 1/sqrt(1 − x)
  const V shrink = L::fnmadd(a2, L::fnmadd(a2, L::fnmadd(a2, 0.3125, 0.375), 0.5), 1.0);  // 1/sqrt(1 + a²)
  return select_l<L>(L::eq(magnitude2, 0.0), v0, scale_l<L>(L::mul(grow, shrink), v));
}

/// What every contact of one call shares.
struct LawUniform {
  double dt = 0;              ///< s
  double tan_phi = 0;         ///< tan φc, eq. 2
  bool fragile = true;        ///< adhesion is lost when the adhesive contact slides
  bool rolling = false;       ///< kr > 0: eqs. 3-4
  bool twisting = false;      ///< ktw > 0: appendix
  bool twist_limited = false; ///< twist_arm ≥ 0: plastic twisting limit
};

/// Per-contact inputs of the law in lanes (see ContactLawParams, ContactGeometry, RelativeMotion).
template <class L>
struct LawInput {
  using V = typename L::V;
  V kn, ks, kr, ktw, roll_arm, twist_arm, adhesion;
  Vec3L<V> normal;
  V overlap, arm_i, arm_j;
  Vec3L<V> contact_velocity, relative_spin, mean_spin;
};

/// History in lanes (see ContactState).
template <class L>
struct LawState {
  using V = typename L::V;
  Vec3L<V> shear_force, rolling_moment;
  V twisting_moment;
  typename L::M adhesive;
};

/// Results in lanes (see ContactForces).
template <class L>
struct LawForces {
  using V = typename L::V;
  Vec3L<V> force_on_j, torque_on_i, torque_on_j;
  V normal_force;
};

/// Advances contacts by one step (eqs. 1-8, appendix). Returns, per lane, whether the contact
/// holds; where it is lost (tension beyond the adhesion, an unbonded contact that separated, or
/// an adhesive one that broke in shear under tension) the state and forces of that lane are
/// meaningless and the caller drops its history. NaN inputs compare false everywhere, as in a
/// branchy law: such a contact holds, with NaN forces, and the run's checks report it.
template <class L>
[[gnu::always_inline]] inline typename L::M contact_law_lanes(const LawUniform& u, const LawInput<L>& in,
                                                              LawState<L>& s, LawForces<L>& out) {
  using V = typename L::V;
  using M = typename L::M;
  const Vec3L<V>& n = in.normal;
  const V fn = L::mul(in.kn, in.overlap);  // eq. 1, compression positive
  M adhesive = s.adhesive;
  // Eq. 7: tension is resisted only by an adhesive contact, up to FnA.
  const M lost_tension = L::landnot(L::lt(in.overlap, 0.0), L::land(adhesive, L::ge(fn, L::neg(in.adhesion))));

  // Eq. 2: incremental shear force, carried into the new tangent plane first.
  const V twist_angle = L::mul(dot_l<L>(in.mean_spin, n), u.dt);
  Vec3L<V> fs = carry_into_tangent_plane_l<L>(s.shear_force, n, twist_angle);
  fs = fnmadd_l<L>(L::mul(in.ks, u.dt), tangential_l<L>(in.contact_velocity, n), fs);
  // Eq. 8 (eq. 2 without adhesion): Coulomb limit with the signed Fn (compression positive):
  // |Fs| <= Fn tanφc + FsA. The paper writes ‖Fn‖; the two agree on every compressed contact.
  // On an adhesive contact in tension (only while adhesion is on, during compaction) the signed
  // form makes the bond weaker in shear the harder it is pulled, down to FsA − FnA tanφc at the
  // tensile limit of eq. 7 (a Mohr–Coulomb envelope with cohesion), where ‖Fn‖ would make a
  // pulled bond stronger. The rolling and twisting limits use |Fn| (a moment limit cannot be
  // negative). Two-sphere tests: ContactLaw.Eq8In*.
  // Fn tan φc is rounded before the adhesion is added (as the law always did: the product is
  // also the limit of a broken bond), hence L::opaque: no FMA.
  const V fn_tan_phi = L::opaque(L::mul(fn, u.tan_phi));
  const V fs_lim = L::add(fn_tan_phi, L::select(adhesive, in.adhesion, 0.0));
  V fs_max = L::select(L::gt(fs_lim, 0.0), fs_lim, 0.0);
  const V fs2 = dot_l<L>(fs, fs);
  const M slip = L::gt(fs2, L::mul(fs_max, fs_max));
  // A fragile bond breaks in shear: friction alone from now on, and lost if in tension.
  const M broken = u.fragile ? L::land(slip, adhesive) : L::none();
  adhesive = L::landnot(adhesive, broken);
  const M lost_broken = L::land(broken, L::lt(fn, 0.0));
  fs_max = L::select(broken, fn_tan_phi, fs_max);
  const V slip_scale = L::select(L::gt(fs2, 0.0), L::div(fs_max, L::sqrt(fs2)), 0.0);
  fs = select_l<L>(slip, scale_l<L>(slip_scale, fs), fs);
  s.shear_force = fs;
  s.adhesive = adhesive;

  Vec3L<V> moment{0.0, 0.0, 0.0};  // rolling + twisting moment on sphere j
  if (u.rolling) {  // eqs. 3-4
    Vec3L<V> mr = carry_into_tangent_plane_l<L>(s.rolling_moment, n, twist_angle);
    mr = fnmadd_l<L>(L::mul(in.kr, u.dt), tangential_l<L>(in.relative_spin, n), mr);
    const V mr_max = L::mul(L::abs(fn), in.roll_arm);
    const V mr2 = dot_l<L>(mr, mr);
    const M limited = L::gt(mr2, L::mul(mr_max, mr_max));
    mr = select_l<L>(limited, scale_l<L>(L::div(mr_max, L::sqrt(mr2)), mr), mr);
    s.rolling_moment = mr;
    moment = mr;
  }
  if (u.twisting) {  // appendix, eq. 14 (incremental), optional plastic limit
    V mt = L::fnmadd(L::mul(in.ktw, dot_l<L>(in.relative_spin, n)), u.dt, s.twisting_moment);
    if (u.twist_limited) {
      const V hi = L::mul(L::abs(fn), in.twist_arm);
      const V lo = L::neg(hi);
      mt = L::select(L::lt(mt, lo), lo, L::select(L::lt(hi, mt), hi, mt));  // std::clamp
    }
    s.twisting_moment = mt;
    moment = fmadd_l<L>(mt, n, moment);
  }

  // Forces act at the contact point: shear gives torques on both spheres, moments are ±.
  const Vec3L<V> nxfs = cross_l<L>(n, fs);
  out.force_on_j = fmadd_l<L>(fn, n, fs);
  out.torque_on_i = {L::fnmsub(in.arm_i, nxfs.x, moment.x), L::fnmsub(in.arm_i, nxfs.y, moment.y),
                     L::fnmsub(in.arm_i, nxfs.z, moment.z)};  // −arm_i·(n × Fs) − M
  out.torque_on_j = fnmadd_l<L>(in.arm_j, nxfs, moment);      // M − arm_j·(n × Fs)
  out.normal_force = fn;
  return L::lnot(L::lor(lost_tension, lost_broken));
}

/// Carries a stored tangential vector into the new tangent plane (one contact; see
/// carry_into_tangent_plane_l).
inline Vec3 carry_into_tangent_plane(const Vec3& v, const Vec3& n, double twist_angle) {
  const Vec3L<double> r = carry_into_tangent_plane_l<ScalarLanes>({v.x, v.y, v.z}, {n.x, n.y, n.z}, twist_angle);
  return {r.x, r.y, r.z};
}

/// Tangential part of a vector (eq. 4).
inline Vec3 tangential(const Vec3& v, const Vec3& n) {
  const Vec3L<double> r = tangential_l<ScalarLanes>({v.x, v.y, v.z}, {n.x, n.y, n.z});
  return {r.x, r.y, r.z};
}

/// Advances one contact by one step: contact_law_lanes on one lane, the operations the
/// simulation runs. Returns false when the contact is lost (tension beyond the adhesion, or an
/// unbonded contact that separated): the caller then drops its history (`s` is left as it was).
inline bool apply_contact_law(const ContactLawParams& p, const ContactGeometry& g, const RelativeMotion& m,
                              double dt, ContactState& s, ContactForces& out) {
  using L = ScalarLanes;
  const auto l = [](const Vec3& v) { return Vec3L<double>{v.x, v.y, v.z}; };
  const auto v3 = [](const Vec3L<double>& v) { return Vec3{v.x, v.y, v.z}; };
  const LawUniform u{dt, p.tan_phi, p.fragile, p.kr > 0.0, p.ktw > 0.0, p.twist_arm >= 0.0};
  const LawInput<L> in{p.kn, p.ks, p.kr, p.ktw, p.roll_arm, p.twist_arm, p.adhesion,
                       l(g.normal), g.overlap, g.arm_i, g.arm_j,
                       l(m.contact_velocity), l(m.relative_spin), l(m.mean_spin)};
  LawState<L> st{l(s.shear_force), l(s.rolling_moment), s.twisting_moment, s.adhesive};
  LawForces<L> f;
  if (!contact_law_lanes<L>(u, in, st, f)) return false;
  s.shear_force = v3(st.shear_force);
  s.rolling_moment = v3(st.rolling_moment);
  s.twisting_moment = st.twisting_moment;
  s.adhesive = st.adhesive;
  out.force_on_j = v3(f.force_on_j);
  out.torque_on_i = v3(f.torque_on_i);
  out.torque_on_j = v3(f.torque_on_j);
  out.normal_force = f.normal_force;
  return true;
}

}  // namespace grainfit
