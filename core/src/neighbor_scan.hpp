#pragma once
// The candidate scan of the neighbour-list rebuild (neighbors.cpp): particle p against one run
// of consecutive bins, whose positions and radii lie in bin order as structure of arrays. It
// keeps the candidates q > p that are not far along any axis: min(|Δ|, L − |Δ|), a lower bound
// on the minimum image's component (to round-off, far inside the margin), above the reach
// (R_p + R_q + skin)(1 + 1e-6). The exact distance test follows in the rebuild; this one only
// drops the bulk of the 27 bins' particles, without a branch per candidate.
// Internal to core/src.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
// GCC 12's own AVX-512 headers trip -Wmaybe-uninitialized (_mm512_undefined_pd in min_pd),
// as in integrator.cpp.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace grainfit::neighbor_scan {

// Bin-ordered copies of the particles' centres (m), radii (m) and indices.
struct Binned {
  const double *x, *y, *z, *r;
  const std::uint32_t* index;
};

// The particle the scan is for.
struct Probe {
  std::uint32_t p;
  double x, y, z;  // m, centre
  double r;        // m, radius
  double skin;     // m
  double Lx, Ly, Lz;  // m, cell edges
};

// Appends to `near` the kept candidates among bin-ordered entries [begin, end); returns the new
// count. `near` has 8 entries of slack past any count it can reach (the vector path stores
// eight lanes and advances by those kept).
inline std::size_t scan(const Binned& b, const Probe& s, std::size_t begin, std::size_t end, std::uint32_t* near,
                        std::size_t n_near) {
  std::size_t k = begin;
#if defined(__AVX512F__) && defined(__AVX512VL__)
  const __m512d px = _mm512_set1_pd(s.x), py = _mm512_set1_pd(s.y), pz = _mm512_set1_pd(s.z);
  const __m512d Lx = _mm512_set1_pd(s.Lx), Ly = _mm512_set1_pd(s.Ly), Lz = _mm512_set1_pd(s.Lz);
  const __m512d rp = _mm512_set1_pd(s.r), skin = _mm512_set1_pd(s.skin), margin = _mm512_set1_pd(1.0 + 1e-6);
  const __m256i pv = _mm256_set1_epi32(static_cast<int>(s.p));
  const __m512d sign = _mm512_set1_pd(-0.0);
  auto near_axis = [&](__m512d q, __m512d c, __m512d L, __m512d reject) {  // not far along this axis
    const __m512d a = _mm512_andnot_pd(sign, _mm512_sub_pd(q, c));
    return _mm512_cmp_pd_mask(_mm512_min_pd(a, _mm512_sub_pd(L, a)), reject, _CMP_NGT_UQ);
  };
  for (; k < end; k += 8) {
    const __mmask8 live = end - k >= 8 ? __mmask8(0xff) : static_cast<__mmask8>((1u << (end - k)) - 1);
    const __m256i q = _mm256_maskz_loadu_epi32(live, b.index + k);
    const __m512d rq = _mm512_maskz_loadu_pd(live, b.r + k);
    // (R_p + R_q + skin)·(1 + 1e-6) as the scalar path sums it: ri + rq first, then the skin.
    const __m512d reject = _mm512_mul_pd(_mm512_add_pd(_mm512_add_pd(rp, rq), skin), margin);
    __mmask8 keep = static_cast<__mmask8>(live & _mm256_cmpgt_epu32_mask(q, pv));
    keep &= near_axis(_mm512_maskz_loadu_pd(live, b.x + k), px, Lx, reject);
    keep &= near_axis(_mm512_maskz_loadu_pd(live, b.y + k), py, Ly, reject);
    keep &= near_axis(_mm512_maskz_loadu_pd(live, b.z + k), pz, Lz, reject);
    // Compressed in a register, stored whole (compressing stores to memory are microcoded).
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(near + n_near), _mm256_maskz_compress_epi32(keep, q));
    n_near += static_cast<std::size_t>(__builtin_popcount(keep));
  }
#endif
  for (; k < end; ++k) {
    const std::uint32_t q = b.index[k];
    const double reject = (s.r + b.r[k] + s.skin) * (1.0 + 1e-6);
    const double ax = std::abs(b.x[k] - s.x), ay = std::abs(b.y[k] - s.y), az = std::abs(b.z[k] - s.z);
    const bool far = std::min(ax, s.Lx - ax) > reject || std::min(ay, s.Ly - ay) > reject || std::min(az, s.Lz - az) > reject;
    near[n_near] = q;
    n_near += (q > s.p && !far) ? 1 : 0;
  }
  return n_near;
}

}  // namespace grainfit::neighbor_scan
