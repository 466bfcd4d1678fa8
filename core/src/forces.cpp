#include "grainfit/forces.hpp"

#include <omp.h>
#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
// GCC 12's own AVX-512 headers trip -Wmaybe-uninitialized (_mm512_undefined_pd in the gathers).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <algorithm>
#include <cmath>
#include <vector>

#include "grainfit/contact_law_simd.hpp"
#include "avx512_lanes.hpp"
#include "contact_step_lanes.hpp"
#include "row_lanes_avx512.hpp"

#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__FMA__)
#define GRAINFIT_WIDE_ROWS 1  // eight touching rows at a time in registers (step_eight)
#endif

namespace grainfit {
namespace {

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

// Length of the pre-pass's output buffers (rows, lost rows, each branch component): a block's
// rows and the eight lanes a whole-register store may write past the last one kept.
constexpr std::size_t kScratch = kReductionBlock + 8;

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

// The resultant of the particle whose i-side rows are being walked, kept in registers: its
// j-side rows all came earlier (they have a smaller i), so it is loaded once when its first
// i-side row comes and stored when the rows move on to the next i.
struct Running {
  std::uint32_t k = UINT32_MAX;
  Vec3 F, T;
};

// Stores the running resultant, unless its particle is left to the gather (`summed` marks the
// particles whose rows all fall to this thread; null: all of them).
inline void flush(Running& run, const std::uint8_t* summed, Vec3* F, Vec3* T) {
  if (run.k != UINT32_MAX && (!summed || summed[run.k])) {
    F[run.k] = run.F;
    T[run.k] = run.T;
  }
}

#if defined(__AVX512F__) && defined(__AVX512VL__)
using lanes::load3;
using lanes::Vec8x4;

// For the eight rows (i[q], j[q]): x_j − x_i in x, y, z and R_i + R_j in w. One subtraction per
// row on its [x y z 0] registers (component-wise PairTable::branch's subtractions), R_j in the
// fourth lane of j's and R_i added there after (R_j + R_i, the sum the pass always formed), then
// the eight rows transposed into lane form.
inline Vec8x4 row_differences(const Vec3* x, const double* rad, const std::uint32_t* i, const std::uint32_t* j) {
  __m256d rows[8];
  for (int q = 0; q < 8; ++q) {
    const __m256d d = _mm256_sub_pd(lanes::with_w(load3(x, j[q]), rad[j[q]]), load3(x, i[q]));
    rows[q] = _mm256_mask_add_pd(d, 0x8, d, _mm256_broadcast_sd(rad + i[q]));
  }
  return lanes::to_lanes(rows);
}
#endif

// Overlap pre-pass over rows [begin, end): writes the rows that need the law (touching now, or
// adhesive) to `active` and their branch vectors to bx/by/bz, in row order, and the rows whose
// contact is lost to `lost_rows`. Returns the two counts. Branch-free: about half the rows of a
// dense packing are not touching, and a data-dependent branch on each row mispredicts about as
// often. The vector path computes the same branch vectors as the scalar one (im·L is exact, im ∈
// {−1, 0, 1}); its |d|² may round differently from the law's, which could only change the
// decision for a pair whose distance equals R1 + R2 to the last bit.
struct PrePass {
  std::size_t active = 0, lost = 0;
};

inline double norm2_fma(double x, double y, double z) { return fmadd(z, z, fmadd(y, y, x * x)); }

PrePass overlap_prepass(const Pass& c, const PairTable& pairs, std::size_t begin, std::size_t end,
                        std::uint32_t* active, double* bx, double* by, double* bz, std::uint32_t* lost_rows) {
  const Vec3* x = c.x;
  const double* rad = c.rad;
  const Vec3 L = c.L;
  PrePass n;
  std::size_t r = begin;
#if defined(__AVX512F__) && defined(__AVX512VL__)
  // Eight rows at a time: the two centres and radii of each row (masked loads and broadcasts,
  // no gathers: eight-wide gathers cost about as much as the rest of the pre-pass together),
  // transposed into x, y, z registers and the radius sum; a mask compare, compressed stores.
  {
    const __m512d Lx = _mm512_set1_pd(L.x), Ly = _mm512_set1_pd(L.y), Lz = _mm512_set1_pd(L.z);
    const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    const std::uint32_t* pi = pairs.i.data();
    const std::uint32_t* pj = pairs.j.data();
    const std::uint8_t* pf = pairs.flags.data();
    const auto* pim = pairs.image.data();
    for (; r + 8 <= end; r += 8) {
      // Periodic images: 4 signed bytes per row.
      const __m256i im = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(pim + r));
      const __m512d fx = _mm512_cvtepi32_pd(_mm256_srai_epi32(_mm256_slli_epi32(im, 24), 24));
      const __m512d fy = _mm512_cvtepi32_pd(_mm256_srai_epi32(_mm256_slli_epi32(im, 16), 24));
      const __m512d fz = _mm512_cvtepi32_pd(_mm256_srai_epi32(_mm256_slli_epi32(im, 8), 24));
      const Vec8x4 raw = row_differences(x, rad, pi + r, pj + r);
      const __m512d dx = _mm512_add_pd(raw.x, _mm512_mul_pd(fx, Lx));
      const __m512d dy = _mm512_add_pd(raw.y, _mm512_mul_pd(fy, Ly));
      const __m512d dz = _mm512_add_pd(raw.z, _mm512_mul_pd(fz, Lz));
      const __m512d rsum = raw.w;
#ifdef __FMA__
      const __m512d d2 = _mm512_fmadd_pd(dz, dz, _mm512_fmadd_pd(dy, dy, _mm512_mul_pd(dx, dx)));
#else
      const __m512d d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
#endif
      const __m256i fl = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(pf + r)));
      const __mmask8 adhesive = _mm256_test_epi32_mask(fl, _mm256_set1_epi32(kAdhesive));
      const __mmask8 flagged = _mm256_test_epi32_mask(fl, fl);
      // Apart: |d|² ≥ (R1 + R2)² (false for NaN, which goes to the law) and not adhesive.
      const __mmask8 apart = static_cast<__mmask8>(_mm512_cmp_pd_mask(d2, _mm512_mul_pd(rsum, rsum), _CMP_GE_OQ) & ~adhesive);
      const __mmask8 keep = static_cast<__mmask8>(~apart);
      const __mmask8 lost = static_cast<__mmask8>(apart & flagged);
      const __m256i rows = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(r)), lane);
      // Compressed in registers, then stored whole (compressing stores to memory are
      // microcoded on this CPU, tens of cycles each); the lanes past the kept ones are
      // scratch, overwritten by the next rows (kScratch: the buffers' slack).
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(active + n.active), _mm256_maskz_compress_epi32(keep, rows));
      _mm512_storeu_pd(bx + n.active, _mm512_maskz_compress_pd(keep, dx));
      _mm512_storeu_pd(by + n.active, _mm512_maskz_compress_pd(keep, dy));
      _mm512_storeu_pd(bz + n.active, _mm512_maskz_compress_pd(keep, dz));
      n.active += static_cast<std::size_t>(__builtin_popcount(keep));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(lost_rows + n.lost), _mm256_maskz_compress_epi32(lost, rows));
      n.lost += static_cast<std::size_t>(__builtin_popcount(lost));
    }
  }
#endif
  for (; r < end; ++r) {
    const Vec3 d = pairs.branch(r, x, L);
    const double rsum = rad[pairs.i[r]] + rad[pairs.j[r]];
    const std::uint8_t flags = pairs.flags[r];
    // Apart and not adhesive: not a contact (eq. 1). NaN distances go to the law (and fail there).
    const bool apart = norm2_fma(d.x, d.y, d.z) >= rsum * rsum && !(flags & kAdhesive);
    active[n.active] = static_cast<std::uint32_t>(r);
    bx[n.active] = d.x;
    by[n.active] = d.y;
    bz[n.active] = d.z;
    n.active += !apart;
    lost_rows[n.lost] = static_cast<std::uint32_t>(r);
    n.lost += apart && flags != 0;
  }
  return n;
}

// Where a pass writes its results: the table, and (F non-null) the resultants of the particles
// `summed` marks (null: all of them).
struct Commit {
  PairTable& pairs;
  const std::uint8_t* summed;
  Vec3* F;
  Vec3* T;
  /// Whether the integrator's gather reads the row of (i, j), hence needs its torques in the
  /// table: every row without resultants here, else the rows of a particle not summed here.
  /// (The forces stay in every row: measure() reads them.)
  bool gathered(std::uint32_t i, std::uint32_t j) const { return !F || (summed && !(summed[i] && summed[j])); }
};

// Row r's inputs into contact k of the batch: radii, relative velocity, spins, history (zero
// for a new contact) and whether it is adhesive.
inline void stage_one(const Pass& c, const PairTable& pairs, std::size_t r, ContactBatch& batch, std::size_t k) {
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
inline void commit_one(const Pass& c, const Commit& out, std::size_t r, const ContactBatch& batch, std::size_t k,
                       ForcePassResult& sum, Running& cur) {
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
    if (i != cur.k) {
      flush(cur, out.summed, out.F, out.T);
      cur.k = i;
      cur.F = out.F[i];
      cur.T = out.T[i];
    }
    cur.F += -1.0 * Fj;
    cur.T += Ti;
    if (!out.summed || out.summed[j]) {
      out.F[j] += 1.0 * Fj;
      out.T[j] += Tj;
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

#ifdef GRAINFIT_WIDE_ROWS
using Lanes8 = Avx512Lanes;

// commit_one's running resultant and sums in registers: [x y z ·] rows, the stress's diagonal
// [xx yy zz ·] and off-diagonal [yz xz xy ·], and the largest overlap ratio per lane.
struct WideSums {
  std::uint32_t k;
  __m256d F, T, diagonal, off_diagonal, stiffness;
  __m512d max_ratio;
  std::size_t touching = 0, lost = 0;
  WideSums(const ForcePassResult& s, const Running& run)
      : k(run.k),
        F(_mm256_setr_pd(run.F.x, run.F.y, run.F.z, 0)),
        T(_mm256_setr_pd(run.T.x, run.T.y, run.T.z, 0)),
        diagonal(_mm256_setr_pd(s.stress_sum.xx, s.stress_sum.yy, s.stress_sum.zz, 0)),
        off_diagonal(_mm256_setr_pd(s.stress_sum.yz, s.stress_sum.xz, s.stress_sum.xy, 0)),
        stiffness(_mm256_setr_pd(s.stiffness_sum.x, s.stiffness_sum.y, s.stiffness_sum.z, 0)),
        max_ratio(_mm512_set1_pd(s.max_overlap_ratio)) {}
  void store(ForcePassResult& s, Running& run) const {
    alignas(32) double a[4];
    const auto get = [&a](__m256d v) {
      _mm256_store_pd(a, v);
      return Vec3{a[0], a[1], a[2]};
    };
    run.k = k;
    run.F = get(F);
    run.T = get(T);
    const Vec3 d = get(diagonal), o = get(off_diagonal);
    s.stress_sum.xx = d.x;
    s.stress_sum.yy = d.y;
    s.stress_sum.zz = d.z;
    s.stress_sum.yz = o.x;
    s.stress_sum.xz = o.y;
    s.stress_sum.xy = o.z;
    s.stiffness_sum = get(stiffness);
    // The largest of the lanes: max is exact whatever the order (no NaN reaches the lanes,
    // see step_eight).
    s.max_overlap_ratio = _mm512_reduce_max_pd(max_ratio);
    s.touching += touching;
    s.lost += lost;
  }
};

// Eight rows through stage_one, the law and commit_one in registers, without the batch's
// arrays: the rows' inputs gathered in row form ([x y z w] registers) and transposed into
// lanes, contact_step_lanes on them (the batch's operations), the results transposed back into
// row form, then each row's stores and sums in row order with commit_one's operations lane by
// lane (the stress's off-diagonal terms from permuted copies of the force and branch:
// [F_y F_x F_x]·[d_z d_z d_y] + [F_z F_z F_y]·[d_y d_x d_x]), so the bits are those of the
// batch path. `bx`, `by`, `bz`: the eight rows' branch vectors.
inline void step_eight(const Pass& c, const Commit& out, const std::uint32_t* rows, const double* bx,
                       const double* by, const double* bz, WideSums& acc) {
  PairTable& pairs = out.pairs;
  std::uint32_t pi[8], pj[8];
  __mmask8 adhesive = 0;
  StepInput<Lanes8> in;
  LawState<Lanes8> state;
  {
    __m256d motion[8], spin_i[8], spin_j[8], shear[8], rolling[8];
    for (int q = 0; q < 8; ++q) {
      const std::size_t r = rows[q];
      const std::uint32_t i = pi[q] = pairs.i[r], j = pj[q] = pairs.j[r];
      motion[q] = lanes::with_w(_mm256_sub_pd(load3(c.v, j), load3(c.v, i)), c.rad[j]);  // [v_j − v_i, R_j]
      spin_i[q] = lanes::with_w(load3(c.w, i), c.rad[i]);                                   // [ω_i, R_i]
      spin_j[q] = load3(c.w, j);
      const std::uint8_t flags = pairs.flags[r];
      const bool touching = flags & kTouching;
      const __mmask8 history = touching ? 0x7 : 0x0;  // a new contact starts from zero history
      shear[q] = load3(pairs.shear_force.data(), r, history);
      if (c.twisting && touching) shear[q] = lanes::with_w(shear[q], pairs.twisting_moment[r]);
      rolling[q] = load3(pairs.rolling_moment.data(), r, history);
      adhesive = static_cast<__mmask8>(adhesive | (((touching ? flags : c.new_flags) & kAdhesive) != 0) << q);
    }
    const Vec8x4 m = lanes::to_lanes(motion), a = lanes::to_lanes(spin_i), b = lanes::to_lanes(spin_j);
    const Vec8x4 h = lanes::to_lanes(shear), g = lanes::to_lanes(rolling);
    in.branch = {_mm512_loadu_pd(bx), _mm512_loadu_pd(by), _mm512_loadu_pd(bz)};
    in.ri = a.w;
    in.rj = m.w;
    in.motion = {m.x, m.y, m.z};
    in.spin_i = {a.x, a.y, a.z};
    in.spin_j = {b.x, b.y, b.z};
    state.shear_force = {h.x, h.y, h.z};
    state.rolling_moment = {g.x, g.y, g.z};
    state.twisting_moment = c.twisting ? V8(h.w) : V8(0.0);
    state.adhesive = adhesive;
  }
  StepResult<Lanes8> res;
  contact_step_lanes<Lanes8>(c.law, in, state, res);

  const __m512d zero = _mm512_setzero_pd();
  const LawForces<Lanes8>& f = res.forces;
  __m256d force[8], branch[8], normal2[8], torque_i[8], torque_j[8], shear[8], rolling[8];
  lanes::to_rows(f.force_on_j.x.v, f.force_on_j.y.v, f.force_on_j.z.v, res.kn.v, force);  // [F_j, Kn]
  lanes::to_rows(in.branch.x.v, in.branch.y.v, in.branch.z.v, zero, branch);
  lanes::to_rows(res.normal2.x.v, res.normal2.y.v, res.normal2.z.v, zero, normal2);
  lanes::to_rows(f.torque_on_i.x.v, f.torque_on_i.y.v, f.torque_on_i.z.v, zero, torque_i);
  lanes::to_rows(f.torque_on_j.x.v, f.torque_on_j.y.v, f.torque_on_j.z.v, zero, torque_j);
  lanes::to_rows(state.shear_force.x.v, state.shear_force.y.v, state.shear_force.z.v, state.twisting_moment.v, shear);
  lanes::to_rows(state.rolling_moment.x.v, state.rolling_moment.y.v, state.rolling_moment.z.v, zero, rolling);
  const unsigned holds = res.holds, adhesive_now = state.adhesive;
  // std::max(acc, ratio) over the held contacts: vmaxpd returns its second operand (acc) when
  // the first is NaN, as std::max keeps acc then.
  acc.max_ratio = _mm512_mask_max_pd(acc.max_ratio, res.holds, res.overlap_ratio.v, acc.max_ratio);
  const unsigned held = static_cast<unsigned>(__builtin_popcount(holds));
  acc.touching += held;
  acc.lost += 8 - held;
  const __m256d half = _mm256_set1_pd(0.5);
  for (int q = 0; q < 8; ++q) {
    const std::size_t r = rows[q];
    if (!((holds >> q) & 1u)) {
      pairs.reset_row(r);
      continue;
    }
    const std::uint32_t i = pi[q], j = pj[q];
    pairs.flags[r] = static_cast<std::uint8_t>(((adhesive_now >> q) & 1u) ? (kTouching | kAdhesive) : kTouching);
    lanes::store3(pairs.shear_force.data(), r, shear[q]);
    lanes::store3(pairs.rolling_moment.data(), r, rolling[q]);
    if (c.twisting) _mm_store_sd(&pairs.twisting_moment[r], _mm256_extractf128_pd(_mm256_permute4x64_pd(shear[q], _MM_SHUFFLE(3, 3, 3, 3)), 0));
    const __m256d Fj = force[q], d = branch[q];
    lanes::store3(pairs.force_on_j.data(), r, Fj);
    if (out.gathered(i, j)) {
      lanes::store3(pairs.torque.data(), 2 * r, torque_i[q]);
      lanes::store3(pairs.torque.data(), 2 * r + 1, torque_j[q]);
    }
    if (out.F) {
      if (i != acc.k) {
        if (acc.k != UINT32_MAX && (!out.summed || out.summed[acc.k])) {
          lanes::store3_split(out.F, acc.k, acc.F);
          lanes::store3_split(out.T, acc.k, acc.T);
        }
        acc.k = i;
        acc.F = lanes::load3_split(out.F, i);
        acc.T = lanes::load3_split(out.T, i);
      }
      acc.F = _mm256_sub_pd(acc.F, Fj);  // F + (−1·F_j): the same rounding
      acc.T = _mm256_add_pd(acc.T, torque_i[q]);
      if (!out.summed || out.summed[j]) {
        lanes::store3_split(out.F, j, _mm256_add_pd(lanes::load3_split(out.F, j), Fj));
        lanes::store3_split(out.T, j, _mm256_add_pd(lanes::load3_split(out.T, j), torque_j[q]));
      }
    }
    acc.diagonal = _mm256_fmadd_pd(Fj, d, acc.diagonal);
    const __m256d cross = _mm256_fmadd_pd(_mm256_permute4x64_pd(Fj, _MM_SHUFFLE(3, 0, 0, 1)),
                                          _mm256_permute4x64_pd(d, _MM_SHUFFLE(3, 1, 2, 2)),
                                          _mm256_mul_pd(_mm256_permute4x64_pd(Fj, _MM_SHUFFLE(3, 1, 2, 2)),
                                                        _mm256_permute4x64_pd(d, _MM_SHUFFLE(3, 0, 0, 1))));
    acc.off_diagonal = _mm256_fmadd_pd(half, cross, acc.off_diagonal);
    acc.stiffness = _mm256_fmadd_pd(_mm256_permute4x64_pd(Fj, _MM_SHUFFLE(3, 3, 3, 3)), normal2[q], acc.stiffness);
  }
}
#endif

// Rows [begin, end) of one reduction block: the pre-pass, then the law on the rows it kept;
// every sum below runs in row order. Returns the number of rows in `active` (the law ran on
// them; those it lost are zeroed).
//
// One out-of-line copy for every caller: GCC contracts a·b + c into FMAs (C++ allows it), and
// which products it fuses can differ between two inlined copies of the same source, which would
// change the last bits of the stress sums between the one-thread and the threaded pass.
//
// With F and T, each contact is also added to its two particles' resultants as it is computed,
// in row order: the gather's terms (sign·force with sign ±1, exact; the torque) in the gather's
// order (forces.hpp). To all particles when `summed` is null, else to the marked ones.
[[gnu::noinline]] std::size_t run_block(const Pass& c, PairTable& pairs, std::size_t begin, std::size_t end,
                                        std::uint32_t* active, double* branch, std::uint32_t* lost_rows,
                                        ForcePassResult& acc, const std::uint8_t* summed = nullptr,
                                        Vec3* F = nullptr, Vec3* T = nullptr, Running* run = nullptr) {
  double* bx = branch;
  double* by = branch + kScratch;
  double* bz = branch + 2 * kScratch;
  const PrePass pre = overlap_prepass(c, pairs, begin, end, active, bx, by, bz, lost_rows);
  for (std::size_t q = 0; q < pre.lost; ++q) pairs.reset_row(lost_rows[q]);
  acc.lost += pre.lost;
  const std::size_t n_active = pre.active;

  // The law on the kept rows, written back in row order: eight at a time in registers where
  // the build has AVX-512 and FMA, the rest through the batch. The running resultant and the
  // sums in locals (registers), not through `run` and `acc`: stored and reloaded through
  // memory on every row, their halves failed store-to-load forwarding (and `acc` may alias
  // the rows written below).
  Running cur = run ? *run : Running{};
  ForcePassResult sum = acc;
  const Commit out{pairs, summed, F, T};
  std::size_t q0 = 0;
#ifdef GRAINFIT_WIDE_ROWS
  if (n_active >= 8) {
    WideSums wide(sum, cur);
    for (; q0 + 8 <= n_active; q0 += 8) step_eight(c, out, active + q0, bx + q0, by + q0, bz + q0, wide);
    wide.store(sum, cur);
  }
#endif
  // The rest (every row in builds without AVX-512), kCapacity at a time through the batch:
  // stage their inputs (the branch vectors are there already), run the law, write the results
  // back in row order.
  ContactBatch batch;
  for (; q0 < n_active; q0 += ContactBatch::kCapacity) {
    const std::size_t m = std::min(ContactBatch::kCapacity, n_active - q0);
    const std::uint32_t* rows = active + q0;
    batch.bx = bx + q0;
    batch.by = by + q0;
    batch.bz = bz + q0;
    std::fill(std::begin(batch.adhesive), std::end(batch.adhesive), std::uint8_t{0});
    std::fill(std::begin(batch.holds), std::end(batch.holds), std::uint8_t{0});
    for (std::size_t k = 0; k < m; ++k) stage_one(c, pairs, rows[k], batch, k);
    contact_law_batch(c.law, batch, m);
    for (std::size_t k = 0; k < m; ++k) commit_one(c, out, rows[k], batch, k, sum, cur);
  }
  acc = sum;
  if (run) *run = cur;
  return n_active;
}

Pass make_pass(const ContactModel& model, bool adhesion_on, const Particles& particles,
               const PeriodicCell& cell, double dt) {
  Pass c;
  c.model = &model;
  c.x = particles.position.data();
  c.v = particles.velocity.data();
  c.w = particles.angular_velocity.data();
  c.rad = particles.radius.data();
  c.L = cell.length;
  c.law = make_batch_setup(model, cell.velocity_gradient, dt);
  c.twisting = model.twisting();
  c.new_flags = adhesion_on ? (kTouching | kAdhesive) : kTouching;
  return c;
}

ForcePassResult reduce(const std::vector<ForcePassResult>& partial) {
  ForcePassResult total;
  for (const ForcePassResult& p : partial) {  // fixed order: independent of the thread count
    total.stress_sum += p.stress_sum;
    total.stiffness_sum += p.stiffness_sum;
    total.max_overlap_ratio = std::max(total.max_overlap_ratio, p.max_overlap_ratio);
    total.touching += p.touching;
    total.lost += p.lost;
  }
  return total;
}

}  // namespace


ForcePassResult compute_contact_forces(const ContactModel& model, bool adhesion_on,
                                       const Particles& particles, const PeriodicCell& cell,
                                       double dt, PairTable& pairs, bool threaded) {
  const std::size_t rows = pairs.size();
  const std::size_t blocks = (rows + kReductionBlock - 1) / kReductionBlock;
  std::vector<ForcePassResult> partial(blocks);
  const Pass c = make_pass(model, adhesion_on, particles, cell, dt);

#pragma omp parallel if (threaded && blocks > 1)
  {
    std::vector<std::uint32_t> active(kScratch), lost(kScratch);
    std::vector<double> branch(3 * kScratch);
#pragma omp for schedule(static)
    for (std::size_t b = 0; b < blocks; ++b) {
      ForcePassResult acc;
      run_block(c, pairs, b * kReductionBlock, std::min(rows, (b + 1) * kReductionBlock), active.data(), branch.data(),
                lost.data(), acc);
      partial[b] = acc;
    }
  }
  return reduce(partial);
}

ForcePassResult compute_contact_forces(const ContactModel& model, bool adhesion_on,
                                       Particles& particles, const PeriodicCell& cell, double dt,
                                       PairTable& pairs, bool threaded, ForceWorkspace& ws) {
  const std::size_t rows = pairs.size();
  const std::size_t n = particles.size();
  const std::size_t blocks = (rows + kReductionBlock - 1) / kReductionBlock;
  std::vector<ForcePassResult> partial(blocks);
  const Pass c = make_pass(model, adhesion_on, particles, cell, dt);
  Vec3* F = particles.force.data();
  Vec3* T = particles.torque.data();
  const std::uint32_t* offset = pairs.particle_offset.data();
  const std::uint32_t* entry = pairs.entry.data();

#pragma omp parallel if (threaded && blocks > 1)
  {
    const int nt = omp_get_num_threads();
    const int t = omp_get_thread_num();
#pragma omp single
    {
      if (ws.active_rows.size() < static_cast<std::size_t>(nt)) {
        ws.active_rows.resize(nt);
        ws.lost_rows.resize(nt);
        ws.branch.resize(nt);
      }
      // Contiguous runs of blocks per thread, so that most particles have all their rows
      // (spatially sorted, neighbours have close indices) on one thread.
      ws.block_owner.resize(blocks);
      for (int u = 0; u < nt; ++u)
        for (std::size_t b = blocks * u / nt; b < blocks * (u + 1) / nt; ++b) ws.block_owner[b] = u;
      if (nt > 1) ws.summed.resize(n);
      else ws.summed.clear();
    }
    // Zero the resultants; mark those whose rows all fall to one thread.
    if (nt > 1) {
      const int* owner = ws.block_owner.data();
      std::uint8_t* summed = ws.summed.data();
#pragma omp for schedule(static)
      for (std::size_t k = 0; k < n; ++k) {
        F[k] = {};
        T[k] = {};
        const std::uint32_t e0 = offset[k], e1 = offset[k + 1];
        summed[k] = e0 == e1 || owner[(entry[e0] >> 1) / kReductionBlock] == owner[(entry[e1 - 1] >> 1) / kReductionBlock];
      }
    } else {
      std::fill(particles.force.begin(), particles.force.end(), Vec3{});
      std::fill(particles.torque.begin(), particles.torque.end(), Vec3{});
    }
    std::vector<std::uint32_t>& active = ws.active_rows[t];
    std::vector<std::uint32_t>& lost = ws.lost_rows[t];
    std::vector<double>& branch = ws.branch[t];
    active.resize(kScratch);
    lost.resize(kScratch);
    branch.resize(3 * kScratch);
    Running run;
    const std::size_t b0 = blocks * t / nt, b1 = blocks * (t + 1) / nt;
    for (std::size_t b = b0; b < b1; ++b) {
      ForcePassResult acc;
      const std::size_t begin = b * kReductionBlock, end = std::min(rows, (b + 1) * kReductionBlock);
      run_block(c, pairs, begin, end, active.data(), branch.data(), lost.data(), acc, nt > 1 ? ws.summed.data() : nullptr,
                F, T, &run);
      partial[b] = acc;
    }
    flush(run, nt > 1 ? ws.summed.data() : nullptr, F, T);
  }
  return reduce(partial);
}

}  // namespace grainfit
