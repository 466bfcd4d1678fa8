// The batch entry points of contact_law_simd.hpp: the lane types that load and store a
// ContactBatch (eight contacts in an AVX-512 register, or one), and batch_lanes, which builds
// the law's inputs (eq. 1 geometry, eq. 5 constants, relative motion) and runs
// contact_law_lanes (contact_law.hpp). Kept apart from the contact pass (forces.cpp), which
// stages the rows into a batch and writes the results back.
#include "grainfit/contact_law_simd.hpp"

#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
// GCC 12's own AVX-512 headers trip -Wmaybe-uninitialized (_mm512_undefined_pd behind the intrinsics).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "grainfit/contact_law.hpp"

namespace grainfit {
namespace {

#if defined(__AVX512F__) && defined(__AVX512VL__)
// Eight contacts in the lanes of one AVX-512 register. The operators serve eq. 5's
// contact_stiffness() (products and a division only); the law itself calls Avx512Lanes.
struct V8 {
  __m512d v;
  V8() = default;
  V8(__m512d a) : v(a) {}
  V8(double a) : v(_mm512_set1_pd(a)) {}
};
inline V8 operator+(V8 a, V8 b) { return _mm512_add_pd(a.v, b.v); }
inline V8 operator*(V8 a, V8 b) { return _mm512_mul_pd(a.v, b.v); }
inline V8 operator*(double a, V8 b) { return _mm512_mul_pd(_mm512_set1_pd(a), b.v); }
inline V8 operator/(V8 a, V8 b) { return _mm512_div_pd(a.v, b.v); }
// std::min(a, b) is (b < a) ? b : a.
inline V8 min(V8 a, V8 b) { return _mm512_mask_blend_pd(_mm512_cmp_pd_mask(b.v, a.v, _CMP_LT_OQ), a.v, b.v); }

// The lane type of contact_law_lanes for eight contacts: IEEE add, mul, div, sqrt and fma are
// correctly rounded in each lane as in scalar code, so every lane gets ScalarLanes' bits.
struct Avx512Lanes {
  using V = V8;
  using M = __mmask8;
  static V add(V a, V b) { return _mm512_add_pd(a.v, b.v); }
  static V sub(V a, V b) { return _mm512_sub_pd(a.v, b.v); }
  static V mul(V a, V b) { return _mm512_mul_pd(a.v, b.v); }
  static V div(V a, V b) { return _mm512_div_pd(a.v, b.v); }
  static V sqrt(V a) { return _mm512_sqrt_pd(a.v); }
  static V abs(V a) { return _mm512_castsi512_pd(_mm512_and_epi64(_mm512_castpd_si512(a.v), _mm512_set1_epi64(0x7fffffffffffffffLL))); }
  static V neg(V a) { return _mm512_castsi512_pd(_mm512_xor_epi64(_mm512_castpd_si512(a.v), _mm512_set1_epi64(static_cast<long long>(0x8000000000000000ULL)))); }
  static V opaque(V a) {
    asm("" : "+v"(a.v));
    return a;
  }
  static V fmadd(V a, V b, V c) { return _mm512_fmadd_pd(a.v, b.v, c.v); }
  static V fmsub(V a, V b, V c) { return _mm512_fmsub_pd(a.v, b.v, c.v); }
  static V fnmadd(V a, V b, V c) { return _mm512_fnmadd_pd(a.v, b.v, c.v); }
  static V fnmsub(V a, V b, V c) { return _mm512_fnmsub_pd(a.v, b.v, c.v); }
  static M lt(V a, V b) { return _mm512_cmp_pd_mask(a.v, b.v, _CMP_LT_OQ); }
  static M gt(V a, V b) { return _mm512_cmp_pd_mask(a.v, b.v, _CMP_GT_OQ); }
  static M ge(V a, V b) { return _mm512_cmp_pd_mask(a.v, b.v, _CMP_GE_OQ); }
  static M eq(V a, V b) { return _mm512_cmp_pd_mask(a.v, b.v, _CMP_EQ_OQ); }
  static M land(M a, M b) { return static_cast<M>(a & b); }
  static M lor(M a, M b) { return static_cast<M>(a | b); }
  static M landnot(M a, M b) { return static_cast<M>(a & ~b); }
  static M lnot(M a) { return static_cast<M>(~a); }
  static M none() { return 0; }
  static V select(M m, V a, V b) { return _mm512_mask_blend_pd(m, b.v, a.v); }
  // Contacts [k, k + 8) of a batch (k a multiple of 8).
  static V load(const double* p, std::size_t k) { return _mm512_loadu_pd(p + k); }
  static void store(double* p, std::size_t k, V a) { _mm512_storeu_pd(p + k, a.v); }
  static M load_mask(const std::uint8_t* m, std::size_t k) { return m[k >> 3]; }
  static void store_mask(std::uint8_t* m, std::size_t k, M a) { m[k >> 3] = a; }
};
#endif

// ScalarLanes with the batch's loads and stores: contact k.
struct ScalarBatchLanes : ScalarLanes {
  static V load(const double* p, std::size_t k) { return p[k]; }
  static void store(double* p, std::size_t k, V a) { p[k] = a; }
  static M load_mask(const std::uint8_t* m, std::size_t k) { return (m[k >> 3] >> (k & 7)) & 1u; }
  static void store_mask(std::uint8_t* m, std::size_t k, M a) { ContactBatch::set_bit(m, k, a); }
};

// Contacts k.. of a batch (one, or eight in lanes): the geometry of eq. 1, the relative motion
// with the affine part D·branch of the cell's deformation (velocities are fluctuations about
// it), eq. 5's constants, then the law. Products feeding sums are explicit FMAs, as in the law.
template <class L>
[[gnu::always_inline]] inline void batch_lanes(const ContactBatchSetup& c, ContactBatch& b, std::size_t k) {
  using V = typename L::V;
  using M = typename L::M;
  const Vec3L<V> d{L::load(b.bx, k), L::load(b.by, k), L::load(b.bz, k)};
  const V ri = L::load(b.ri, k), rj = L::load(b.rj, k);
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
  const Vec3L<V> wa{L::load(b.wix, k), L::load(b.wiy, k), L::load(b.wiz, k)};
  const Vec3L<V> wb{L::load(b.wjx, k), L::load(b.wjy, k), L::load(b.wjz, k)};
  // v_j − v_i + D·d − (arm_i·ω_i + arm_j·ω_j) × n: b's surface relative to a's at the contact point.
  const Vec3L<V> dv{L::fmadd(c.D.x, d.x, L::load(b.dvx, k)), L::fmadd(c.D.y, d.y, L::load(b.dvy, k)),
                    L::fmadd(c.D.z, d.z, L::load(b.dvz, k))};
  const Vec3L<V> ws{L::fmadd(in.arm_j, wb.x, L::mul(in.arm_i, wa.x)), L::fmadd(in.arm_j, wb.y, L::mul(in.arm_i, wa.y)),
                    L::fmadd(in.arm_j, wb.z, L::mul(in.arm_i, wa.z))};
  const Vec3L<V> wxn = cross_l<L>(ws, in.normal);
  in.contact_velocity = {L::sub(dv.x, wxn.x), L::sub(dv.y, wxn.y), L::sub(dv.z, wxn.z)};
  in.relative_spin = {L::sub(wb.x, wa.x), L::sub(wb.y, wa.y), L::sub(wb.z, wa.z)};
  in.mean_spin = scale_l<L>(0.5, Vec3L<V>{L::add(wa.x, wb.x), L::add(wa.y, wb.y), L::add(wa.z, wb.z)});

  LawState<L> s;
  s.shear_force = {L::load(b.fsx, k), L::load(b.fsy, k), L::load(b.fsz, k)};
  s.rolling_moment = {L::load(b.mrx, k), L::load(b.mry, k), L::load(b.mrz, k)};
  s.twisting_moment = c.twisting ? L::load(b.mt, k) : V(0.0);
  s.adhesive = L::load_mask(b.adhesive, k);
  const LawUniform u{c.dt, c.tan_phi, c.model->fragile_adhesion, c.rolling, c.twisting, c.twist_limited};
  LawForces<L> f;
  const M holds = contact_law_lanes<L>(u, in, s, f);

  L::store(b.fsx, k, s.shear_force.x);
  L::store(b.fsy, k, s.shear_force.y);
  L::store(b.fsz, k, s.shear_force.z);
  L::store(b.mrx, k, s.rolling_moment.x);
  L::store(b.mry, k, s.rolling_moment.y);
  L::store(b.mrz, k, s.rolling_moment.z);
  if (c.twisting) L::store(b.mt, k, s.twisting_moment);
  L::store_mask(b.adhesive, k, s.adhesive);
  L::store_mask(b.holds, k, holds);
  L::store(b.fx, k, f.force_on_j.x);
  L::store(b.fy, k, f.force_on_j.y);
  L::store(b.fz, k, f.force_on_j.z);
  L::store(b.tix, k, f.torque_on_i.x);
  L::store(b.tiy, k, f.torque_on_i.y);
  L::store(b.tiz, k, f.torque_on_i.z);
  L::store(b.tjx, k, f.torque_on_j.x);
  L::store(b.tjy, k, f.torque_on_j.y);
  L::store(b.tjz, k, f.torque_on_j.z);
  L::store(b.kn, k, in.kn);
  const Vec3L<V> nd{L::mul(in.normal.x, d.x), L::mul(in.normal.y, d.y), L::mul(in.normal.z, d.z)};
  L::store(b.nd2x, k, L::mul(nd.x, nd.x));
  L::store(b.nd2y, k, L::mul(nd.y, nd.y));
  L::store(b.nd2z, k, L::mul(nd.z, nd.z));
  L::store(b.overlap_ratio, k, L::div(in.overlap, rmin));
}

}  // namespace

ContactBatchSetup make_batch_setup(const ContactModel& model, const Vec3& D, double dt) {
  ContactBatchSetup c;
  c.model = &model;
  c.D = D;
  c.dt = dt;
  c.tan_phi = model.tan_friction();
  c.rolling = model.rolling();
  c.twisting = model.twisting();
  c.twist_limited = model.eta_tw >= 0.0;
  return c;
}

// Out of line, one copy each: the scalar path here is the only scalar instance the pass runs.
[[gnu::noinline]] void contact_law_batch_scalar(const ContactBatchSetup& c, ContactBatch& b, std::size_t count) {
  for (std::size_t k = 0; k < count; ++k) batch_lanes<ScalarBatchLanes>(c, b, k);
}

[[gnu::noinline]] void contact_law_batch(const ContactBatchSetup& c, ContactBatch& b, std::size_t count) {
  std::size_t k = 0;
#if defined(__AVX512F__) && defined(__AVX512VL__)
  for (; k + 8 <= count; k += 8) batch_lanes<Avx512Lanes>(c, b, k);
#endif
  for (; k < count; ++k) batch_lanes<ScalarBatchLanes>(c, b, k);
}

bool contact_law_batch_is_vectorised() {
#if defined(__AVX512F__) && defined(__AVX512VL__)
  return true;
#else
  return false;
#endif
}

}  // namespace grainfit
