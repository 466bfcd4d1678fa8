#pragma once
// Moving eight pair rows between "row form" (one row's Vec3 in the low three lanes of a 256-bit
// register, a fourth value in the last lane) and "lane form" (one 512-bit register per
// component, lane q = row q), the form the contact law runs in (contact_law_simd.hpp). The
// contact pass (forces.cpp, contact_rows_eight.hpp) stages its rows' inputs with to_lanes and
// writes the law's results back with to_rows; both are permutations only, so no value changes
// on the way.
// Internal to core/src; compiled only where the build has AVX-512F and VL.
#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>

#include <cstdint>

#include "grainfit/vec3.hpp"

namespace grainfit::lanes {

// Eight rows' vectors in lane form: x, y, z and the fourth value w.
struct Vec8x4 {
  __m512d x, y, z, w;
};

// The three components of a[k] in the low lanes (the fourth is 0). The masked load reads
// nothing past the Vec3, so the last element of an array is safe; mask 0 reads nothing.
inline __m256d load3(const Vec3* a, std::size_t k, __mmask8 mask = 0x7) {
  return _mm256_maskz_loadu_pd(mask, &a[k].x);
}
// The low three lanes to a[k], nothing else written.
inline void store3(Vec3* a, std::size_t k, __m256d v) { _mm256_mask_storeu_pd(&a[k].x, 0x7, v); }
// load3 and store3 as a 16-byte and an 8-byte access: a load that follows a masked store to the
// same Vec3 waits for the store to reach the cache (no store-to-load forwarding from masked
// stores on this CPU), while these forward. For values stored and reloaded within a few rows
// (the particles' resultants).
inline __m256d load3_split(const Vec3* a, std::size_t k) {
  const double* p = &a[k].x;
  return _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p)), _mm_load_sd(p + 2), 1);
}
inline void store3_split(Vec3* a, std::size_t k, __m256d v) {
  double* p = &a[k].x;
  _mm_storeu_pd(p, _mm256_castpd256_pd128(v));
  _mm_store_sd(p + 2, _mm256_extractf128_pd(v, 1));
}
// `v` with its fourth lane replaced by s.
inline __m256d with_w(__m256d v, double s) { return _mm256_mask_blend_pd(0x8, v, _mm256_set1_pd(s)); }

// Row form → lane form: rows[q] = [x y z w] of row q.
inline Vec8x4 to_lanes(const __m256d rows[8]) {
  __m512d pair[4];  // rows 2p and 2p + 1: [x y z w | x y z w]
  for (int p = 0; p < 4; ++p) pair[p] = _mm512_insertf64x4(_mm512_castpd256_pd512(rows[2 * p]), rows[2 * p + 1], 1);
  const __m512i xy = _mm512_setr_epi64(0, 4, 8, 12, 1, 5, 9, 13);  // rows 0-3 (or 4-7): x, then y
  const __m512i zw = _mm512_setr_epi64(2, 6, 10, 14, 3, 7, 11, 15);
  const __m512d xy0 = _mm512_permutex2var_pd(pair[0], xy, pair[1]), xy1 = _mm512_permutex2var_pd(pair[2], xy, pair[3]);
  const __m512d zw0 = _mm512_permutex2var_pd(pair[0], zw, pair[1]), zw1 = _mm512_permutex2var_pd(pair[2], zw, pair[3]);
  return {_mm512_shuffle_f64x2(xy0, xy1, _MM_SHUFFLE(1, 0, 1, 0)), _mm512_shuffle_f64x2(xy0, xy1, _MM_SHUFFLE(3, 2, 3, 2)),
          _mm512_shuffle_f64x2(zw0, zw1, _MM_SHUFFLE(1, 0, 1, 0)), _mm512_shuffle_f64x2(zw0, zw1, _MM_SHUFFLE(3, 2, 3, 2))};
}

// Lane form → row form: rows[q] = [x[q] y[q] z[q] w[q]].
inline void to_rows(__m512d x, __m512d y, __m512d z, __m512d w, __m256d rows[8]) {
  const __m512d xy_even = _mm512_unpacklo_pd(x, y);  // [x0 y0 | x2 y2 | x4 y4 | x6 y6]
  const __m512d xy_odd = _mm512_unpackhi_pd(x, y);   // [x1 y1 | x3 y3 | ...]
  const __m512d zw_even = _mm512_unpacklo_pd(z, w);
  const __m512d zw_odd = _mm512_unpackhi_pd(z, w);
  const __m512i low = _mm512_setr_epi64(0, 1, 8, 9, 2, 3, 10, 11);  // 128-bit chunks a0 b0 a1 b1
  const __m512i high = _mm512_setr_epi64(4, 5, 12, 13, 6, 7, 14, 15);
  const __m512d r02 = _mm512_permutex2var_pd(xy_even, low, zw_even);  // rows 0 and 2
  const __m512d r46 = _mm512_permutex2var_pd(xy_even, high, zw_even);
  const __m512d r13 = _mm512_permutex2var_pd(xy_odd, low, zw_odd);
  const __m512d r57 = _mm512_permutex2var_pd(xy_odd, high, zw_odd);
  rows[0] = _mm512_castpd512_pd256(r02);
  rows[2] = _mm512_extractf64x4_pd(r02, 1);
  rows[4] = _mm512_castpd512_pd256(r46);
  rows[6] = _mm512_extractf64x4_pd(r46, 1);
  rows[1] = _mm512_castpd512_pd256(r13);
  rows[3] = _mm512_extractf64x4_pd(r13, 1);
  rows[5] = _mm512_castpd512_pd256(r57);
  rows[7] = _mm512_extractf64x4_pd(r57, 1);
}

}  // namespace grainfit::lanes
#endif
