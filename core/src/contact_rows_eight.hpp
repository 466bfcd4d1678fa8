#pragma once
// The contact pass's eight-row path (forces.cpp): eight touching rows staged, run through the
// law and written back in registers, with the bits of the one-row path (contact_pass.hpp).
// Internal to core/src, included by forces.cpp only; compiled where the build has AVX-512F, VL
// and FMA (GRAINFIT_WIDE_ROWS).
#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__FMA__)
#define GRAINFIT_WIDE_ROWS 1
#include <immintrin.h>

#include "avx512_lanes.hpp"
#include "contact_pass.hpp"
#include "contact_step_lanes.hpp"
#include "row_lanes_avx512.hpp"

namespace grainfit::contact_pass {

using lanes::load3;
using lanes::Vec8x4;
using Lanes8 = Avx512Lanes;

// commit_one's sums in registers: the stress's diagonal [xx yy zz ·] and off-diagonal
// [yz xz xy ·], Σ Kn (n·branch)² [x y z ·], and the largest overlap ratio per lane.
struct WideSums {
  __m256d diagonal, off_diagonal, stiffness;
  __m512d max_ratio;
  std::size_t touching = 0, lost = 0;
  explicit WideSums(const ForcePassResult& s)
      : diagonal(_mm256_setr_pd(s.stress_sum.xx, s.stress_sum.yy, s.stress_sum.zz, 0)),
        off_diagonal(_mm256_setr_pd(s.stress_sum.yz, s.stress_sum.xz, s.stress_sum.xy, 0)),
        stiffness(_mm256_setr_pd(s.stiffness_sum.x, s.stiffness_sum.y, s.stiffness_sum.z, 0)),
        max_ratio(_mm512_set1_pd(s.max_overlap_ratio)) {}
  void store(ForcePassResult& s) const {
    alignas(32) double a[4];
    const auto get = [&a](__m256d v) {
      _mm256_store_pd(a, v);
      return Vec3{a[0], a[1], a[2]};
    };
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
//
// `count` < 8: a block's last rows, in lanes 0 … count − 1; the caller pads the inputs of the
// other lanes with a copy of the last row (valid loads), and nothing of those lanes is written
// or summed (run_block).
//
// kStaged: the resultants of the particles from Commit::staged_from on go to the staged
// arrays (the first of two threads); a template parameter, not a select on every row, which
// cost the one-thread pass 0.5 ns per particle-step at N = 10,000 (two selects per row in the
// one copy of this loop).
template <bool kStaged>
[[gnu::always_inline]] inline void step_eight(const Pass& c, const Commit& out, const std::uint32_t* rows,
                                             const double* bx, const double* by, const double* bz, WideSums& acc,
                                             int count = 8) {
  PairTable& pairs = out.pairs;
  std::uint32_t pi[8], pj[8];
  __mmask8 adhesive = 0;
  StepInput<Lanes8> in;
  LawState<Lanes8> state;
  {
    // Indices and masks first, then each quantity's eight rows loaded and transposed at once,
    // so that only one quantity's row-form registers are live at a time. Loading all five
    // quantities row by row first kept 40 row registers live, and most went through the stack:
    // this order was 6-7 % faster per step (session 8, experiments/speed_history.md).
    __mmask8 touching = 0;
    for (int q = 0; q < 8; ++q) {
      const std::size_t r = rows[q];
      pi[q] = pairs.i[r];
      pj[q] = pairs.j[r];
      const std::uint8_t flags = pairs.flags[r];
      const bool t = flags & kTouching;
      touching = static_cast<__mmask8>(touching | (t ? 1u : 0u) << q);
      adhesive = static_cast<__mmask8>(adhesive | (((t ? flags : c.new_flags) & kAdhesive) != 0) << q);
    }
    // A new contact starts from zero history.
    const auto history = [touching](int q) { return static_cast<__mmask8>(((touching >> q) & 1u) ? 0x7 : 0x0); };
    const auto gather = [](auto&& row) {
      __m256d v[8];
      for (int q = 0; q < 8; ++q) v[q] = row(q);
      return lanes::to_lanes(v);
    };
    const Vec8x4 m = gather([&](int q) {  // [v_j − v_i, R_j]
      return lanes::with_w(_mm256_sub_pd(load3(c.v, pj[q]), load3(c.v, pi[q])), c.rad[pj[q]]);
    });
    const Vec8x4 a = gather([&](int q) { return lanes::with_w(load3(c.w, pi[q]), c.rad[pi[q]]); });  // [ω_i, R_i]
    const Vec8x4 b = gather([&](int q) { return load3(c.w, pj[q]); });
    const Vec8x4 h = gather([&](int q) {
      const __m256d fs = load3(pairs.shear_force.data(), rows[q], history(q));
      return c.twisting && ((touching >> q) & 1u) ? lanes::with_w(fs, pairs.twisting_moment[rows[q]]) : fs;
    });
    const Vec8x4 g = gather([&](int q) { return load3(pairs.rolling_moment.data(), rows[q], history(q)); });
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
  const unsigned holds = res.holds & ((1u << count) - 1u), adhesive_now = state.adhesive;
  // std::max(acc, ratio) over the held contacts: vmaxpd returns its second operand (acc) when
  // the first is NaN, as std::max keeps acc then.
  acc.max_ratio = _mm512_mask_max_pd(acc.max_ratio, static_cast<__mmask8>(holds), res.overlap_ratio.v, acc.max_ratio);
  const unsigned held = static_cast<unsigned>(__builtin_popcount(holds));
  acc.touching += held;
  acc.lost += static_cast<unsigned>(count) - held;
  const __m256d half = _mm256_set1_pd(0.5);
  for (int q = 0; q < count; ++q) {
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
      if (out.sums(i)) {
        const Commit::Target to = out.target<kStaged>(i);
        lanes::store3_split(to.F, to.k, _mm256_sub_pd(lanes::load3_split(to.F, to.k), Fj));  // F + (−1·F_j): the same rounding
        lanes::store3_split(to.T, to.k, _mm256_add_pd(lanes::load3_split(to.T, to.k), torque_i[q]));
      }
      if (out.sums(j)) {
        const Commit::Target to = out.target<kStaged>(j);
        lanes::store3_split(to.F, to.k, _mm256_add_pd(lanes::load3_split(to.F, to.k), Fj));
        lanes::store3_split(to.T, to.k, _mm256_add_pd(lanes::load3_split(to.T, to.k), torque_j[q]));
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

}  // namespace grainfit::contact_pass
#endif
