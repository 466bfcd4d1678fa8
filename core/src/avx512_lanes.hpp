#pragma once
// The lane type of contact_law_lanes (contact_law.hpp) for eight contacts in the lanes of one
// AVX-512 register. Internal to core/src: the contact law's batch (contact_law_simd.cpp) and
// the contact pass's eight-row path (contact_rows_eight.hpp) run the law in it.
#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

namespace grainfit {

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

}  // namespace grainfit
#endif
