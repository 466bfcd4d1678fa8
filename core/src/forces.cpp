#include "grainfit/forces.hpp"

#include <omp.h>
#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
// GCC 12's own AVX-512 headers trip -Wmaybe-uninitialized (_mm512_undefined_pd in the gathers).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#if defined(__SSE2__)
#include <emmintrin.h>  // _mm_stream_pd (hand_over)
#endif

#include <algorithm>
#include <atomic>
#include <cmath>
#include <utility>
#include <vector>

#include "contact_pass.hpp"
#include "contact_rows_eight.hpp"  // defines GRAINFIT_WIDE_ROWS where the build has the eight-row path
#include "grainfit/contact_law_simd.hpp"
#include "row_lanes_avx512.hpp"
#include "spin_wait.hpp"
#include "team_region.hpp"

namespace grainfit {
namespace {

using namespace contact_pass;

// A thread's bit in ForceWorkspace::adders; none for threads past the eighth (their particles
// are left to the gather).
inline std::uint8_t thread_bit(int t) { return static_cast<std::uint8_t>(t < 8 ? 1u << t : 0u); }

// Length of the pre-pass's output buffers (rows, lost rows, each branch component): a block's
// rows and the eight lanes a whole-register store may write past the last one kept.
constexpr std::size_t kScratch = kReductionBlock + 8;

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


// Rows [begin, end) of one reduction block: the pre-pass, then the law on the rows it kept;
// every sum below runs in row order. Returns the number of rows in `active` (the law ran on
// them; those it lost are zeroed).
//
// Out of line, one copy for every caller: GCC contracts a·b + c into FMAs (C++ allows it), and
// which products it fuses can differ between two inlined copies of the same source, which would
// change the last bits of the stress sums between the one-thread and the threaded pass. (The
// staged copy below is the one exception, checked by the tests.)
//
// With F and T, each contact is also added to its two particles' resultants as it is computed,
// in row order: the gather's terms (sign·force with sign ±1, exact; the torque) in the gather's
// order (forces.hpp). To all particles when `adders` is null, else to those whose bits hold
// `my_bit`. Each row adds straight into F[i] and F[j] (a load, an add, a store): a
// particle's i-side rows come one after another, and the reload of the value just stored
// forwards from the store.
// (A running register for F[i], stored when the rows move on to the next i, measured the same
// speed with more code: a branch on every row, a flush at every block's end.)
//
// kStaged (the first of two threads with StagedSums): a copy of its own, so that the one-thread
// pass keeps its code. With the staged targets chosen in the one copy (a select per row, or a
// branch between two copies of the eight-row loop), the one-thread pass ran 0.5 ns per
// particle-step slower at N = 10,000 (eight alternating rounds, 33.75 against 33.25 ns). Both
// copies contract the same products: test_determinism and test_forces compare their bits.
template <bool kStaged>
[[gnu::noinline]] std::size_t run_block(const Pass& c, PairTable& pairs, std::size_t begin, std::size_t end,
                                        std::uint32_t* active, double* branch, std::uint32_t* lost_rows,
                                        ForcePassResult& acc, const std::uint8_t* adders = nullptr,
                                        std::uint8_t my_bit = 0, Vec3* F = nullptr, Vec3* T = nullptr,
                                        StagedSums* staged = nullptr) {
  double* bx = branch;
  double* by = branch + kScratch;
  double* bz = branch + 2 * kScratch;
  const PrePass pre = overlap_prepass(c, pairs, begin, end, active, bx, by, bz, lost_rows);
  for (std::size_t q = 0; q < pre.lost; ++q) pairs.reset_row(lost_rows[q]);
  acc.lost += pre.lost;
  const std::size_t n_active = pre.active;

  // The law on the kept rows, written back in row order: eight at a time in registers where
  // the build has AVX-512 and FMA (the last 1 … 7 in a partly filled eight), else through the
  // batch. The sums in locals (registers), not through `acc`: stored and reloaded through
  // memory on every row, their halves failed store-to-load forwarding (and `acc` may alias the
  // rows written below).
  ForcePassResult sum = acc;
  Commit out{pairs, adders, my_bit, F, T};
  if constexpr (kStaged) {
    out.staged_from = staged->first;
    out.staged_F = staged->force.data();
    out.staged_T = staged->torque.data();
  }
  std::size_t q0 = 0;
#ifdef GRAINFIT_WIDE_ROWS
  if (n_active > 0) {
    WideSums wide(sum);
    for (; q0 + 8 <= n_active; q0 += 8) step_eight<kStaged>(c, out, active + q0, bx + q0, by + q0, bz + q0, wide);
    // The last 1 … 7 rows, the other lanes a copy of the last (step_eight). Through the batch
    // they cost ~550 cycles a block; one thread, N = 10,000, seven alternating rounds: 33.7 →
    // 33.2 ns per particle-step (N = 2,000: 31.5 → 30.85), the same bits.
    if (q0 < n_active) {
      const int count = static_cast<int>(n_active - q0);
      std::uint32_t rows[8];
      alignas(64) double x[8], y[8], z[8];
      for (int q = 0; q < 8; ++q) {
        const std::size_t from = q0 + static_cast<std::size_t>(std::min(q, count - 1));
        rows[q] = active[from];
        x[q] = bx[from];
        y[q] = by[from];
        z[q] = bz[from];
      }
      step_eight<kStaged>(c, out, rows, x, y, z, wide, count);
      q0 = n_active;
    }
    wide.store(sum);
  }
#endif
  // Builds without AVX-512: every row kCapacity at a time through the batch:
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
    for (std::size_t k = 0; k < m; ++k) commit_one<kStaged>(c, out, rows[k], batch, k, sum);
  }
  acc = sum;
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

// ForceWorkspace::remote for thread t's blocks: the particles of their rows that the threads
// after t advance (advance_share). Those are the j of its last rows (the next thread's first
// particles) and, for the first thread, of its first rows (the periodic wrap): gathered in no
// order the hardware can follow. No particle before its range is in its rows (advance_share).
void list_remote(ForceWorkspace& ws, const PairTable& pairs, std::size_t n, std::size_t blocks, int nt, int t) {
  const std::size_t own_end = advance_share(pairs, n, nt, t).second;
  auto remote = [&](std::uint32_t k) { return k >= own_end; };
  const std::size_t rows = pairs.size();
  const auto [b0, b1] = team_share(blocks, nt, t);
  for (std::size_t b = b0; b < b1; ++b) {
    std::vector<std::uint32_t>& list = ws.remote[b];
    list.clear();
    for (std::size_t r = b * kReductionBlock; r < std::min(rows, (b + 1) * kReductionBlock); ++r) {
      if (remote(pairs.i[r])) list.push_back(pairs.i[r]);
      if (remote(pairs.j[r])) list.push_back(pairs.j[r]);
    }
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
}

// ForceWorkspace::cross_zero and own_zero from the marks: runs of each thread's share, split by
// whether another thread adds to the particle (a bit of adders other than the thread's own).
void list_zero_runs(ForceWorkspace& ws, const PairTable& pairs, std::size_t n, int nt) {
  ws.cross_zero.resize(static_cast<std::size_t>(nt));
  ws.own_zero.resize(static_cast<std::size_t>(nt));
  for (int u = 0; u < nt; ++u) {
    auto& cross = ws.cross_zero[static_cast<std::size_t>(u)];
    auto& own = ws.own_zero[static_cast<std::size_t>(u)];
    cross.clear();
    own.clear();
    const auto [k0, k1] = advance_share(pairs, n, nt, u);
    const std::uint8_t others = static_cast<std::uint8_t>(~thread_bit(u));
    for (std::size_t k = k0; k < k1;) {
      const bool shared = (ws.adders[k] & others) != 0;
      std::size_t last = k + 1;
      while (last < k1 && ((ws.adders[last] & others) != 0) == shared) ++last;
      (shared ? cross : own).emplace_back(static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(last));
      k = last;
    }
  }
}

// Loads the centres, velocities and spins of `particles` (the first and the last component of
// each, so both lines of one that straddles two), which another core's integrator wrote last.
// Two threads at N = 10,000, far placement (~200 ns a line between the cores): for thread 0's
// first block (the periodic wrap, ~470 particles, ~530 lines) this loop takes 2.9 µs, some 35
// misses in flight, and the block's rows then 28 µs instead of 37: met in the law's gathers,
// whose loads wait behind the arithmetic, far fewer of them overlap. Nothing it reads changes
// during the pass.
void read_remote(const Pass& c, const std::vector<std::uint32_t>& particles) {
  double s = 0;
  for (const std::uint32_t k : particles) s += c.x[k].x + c.x[k].z + c.v[k].x + c.v[k].z + c.w[k].x + c.w[k].z;
  volatile double sink = s;  // the loads are the point
  static_cast<void>(sink);
}

// Two threads, from the first thread's `remote` lists and the marks: what depends on the
// second thread's particles that the first thread's rows reach, and on its last block reaching
// each: ForceWorkspace::last_reader (per particle block), StateMirror::groups and StagedSums.
// last_reader and groups are assigned (all −1, all 0) by the caller; `second_first` is the
// second thread's first particle (advance_share), which the caller's marks used too.
void derive_first_thread_reach(ForceWorkspace& ws, const PairTable& pairs, std::size_t n, std::size_t second_begin,
                               std::size_t second_first) {
  StagedSums& st = ws.staged;
  st.first = static_cast<std::uint32_t>(second_first);
  const std::size_t m = n - st.first;
  std::vector<int> last(m, -1);  // per particle from `first` (every remote one is): the last block reaching it
  for (std::size_t b = 0; b < second_begin; ++b)
    for (const std::uint32_t k : ws.remote[b]) last[k - st.first] = static_cast<int>(b);
  st.particles.clear();
  st.slot.assign(m, 0);
  st.hand_over_after.assign(second_begin, {});
  st.take_over_before.assign(ws.wait_for_first.size(), {});
  const std::uint8_t both = static_cast<std::uint8_t>(thread_bit(0) | thread_bit(1));
  for (std::size_t q = 0; q < m; ++q) {
    if (last[q] < 0) continue;
    const std::uint32_t k = st.first + static_cast<std::uint32_t>(q);
    int& reader = ws.last_reader[k / kParticleBlock];
    reader = std::max(reader, last[q]);
    ws.mirror.groups[k / 8] = 1;
    const std::uint32_t s = static_cast<std::uint32_t>(st.particles.size());
    st.slot[q] = s;
    st.particles.push_back(k);
    st.hand_over_after[static_cast<std::size_t>(last[q])].push_back(s);
    if (ws.adders[k] == both)  // the second thread continues it in its block of its first row of k
      st.take_over_before[(pairs.entry[ws.gather_from[k]] >> 1) / kReductionBlock - second_begin].push_back(s);
  }
  st.force.assign(m, Vec3{});
  st.torque.assign(m, Vec3{});
  st.mail.resize(st.particles.size());
  st.version = pairs.gather_version;
}

// The first thread, after a block: hands the sums whose last row it was over to the second
// thread, whole lines past the cache, and zeroes its own for the next pass (its lines).
void hand_over(StagedSums& st, const std::vector<std::uint32_t>& slots) {
  for (const std::uint32_t s : slots) {
    const std::uint32_t q = st.particles[s] - st.first;
    Vec3& f = st.force[q];
    Vec3& t = st.torque[q];
    double* to = st.mail[s].force;
#if defined(__SSE2__)
    _mm_stream_pd(to, _mm_set_pd(f.y, f.x));
    _mm_stream_pd(to + 2, _mm_set_pd(t.x, f.z));
    _mm_stream_pd(to + 4, _mm_set_pd(t.z, t.y));
    _mm_stream_pd(to + 6, _mm_setzero_pd());  // the pad: the whole line is written
#else
    to[0] = f.x, to[1] = f.y, to[2] = f.z, to[3] = t.x, to[4] = t.y, to[5] = t.z;
#endif
    f = {};
    t = {};
  }
#if defined(__SSE2__)
  if (!slots.empty()) _mm_sfence();  // the stores before the release that publishes them
#endif
}

// Sizes the workspace for a team of nt threads, assigns the reduction blocks to them, and says
// whether the marks of the last pass hold for this table and team.
bool prepare_workspace(ForceWorkspace& ws, const PairTable& pairs, std::size_t n, std::size_t blocks, int nt) {
  const std::size_t threads = static_cast<std::size_t>(nt);
  if (ws.active_rows.size() < threads) {
    ws.active_rows.resize(threads);
    ws.lost_rows.resize(threads);
    ws.branch.resize(threads);
  }
  ws.wait_scratch.resize(threads);
  ws.rows_seconds.assign(threads, 0.0);
  ws.block_owner.resize(blocks);
  ws.remote.resize(blocks);
  for (int u = 0; u < nt; ++u) {
    const auto [first, last] = team_share(blocks, nt, u);
    for (std::size_t b = first; b < last; ++b) ws.block_owner[b] = u;
  }
  const bool kept = nt > 1 && pairs.gather_version != 0 && ws.marks_version == pairs.gather_version &&
                    ws.marks_threads == nt && ws.summed.size() == n &&
                    (nt != 2 || ws.staged.version == pairs.gather_version);
  if (nt > 1) {
    ws.summed.resize(n);
    ws.adders.resize(n);
    ws.gather_from.resize(n);
  } else {
    ws.summed.clear();
    ws.adders.clear();
    ws.gather_from.clear();
    ws.unsummed.clear();
  }
  return kept;
}

}  // namespace

std::pair<std::size_t, std::size_t> advance_share(const PairTable& pairs, std::size_t n, int nt, int t) {
  const std::size_t rows = pairs.size();
  const std::size_t blocks = (rows + kReductionBlock - 1) / kReductionBlock;
  // Where thread u's particles begin: the first i of its rows (none: n).
  auto start = [&](int u) -> std::size_t {
    if (u == 0) return 0;
    if (u >= nt) return n;
    const std::size_t r = team_share(blocks, nt, u).first * kReductionBlock;
    if (r >= rows) return n;
    const std::size_t i = pairs.i[r];
    return std::min(n, i - i % 8);
  };
  return {start(t), start(t + 1)};
}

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
      run_block<false>(c, pairs, b * kReductionBlock, std::min(rows, (b + 1) * kReductionBlock), active.data(), branch.data(),
                lost.data(), acc);
      partial[b] = acc;
    }
  }
  return reduce(partial);
}

ContactPassTeam::ContactPassTeam(const ContactModel& model, bool adhesion_on, Particles& particles,
                                 const PeriodicCell& cell, double dt, PairTable& pairs, bool threaded,
                                 ForceWorkspace& workspace)
    : model_(model), adhesion_on_(adhesion_on), particles_(particles), cell_(cell), dt_(dt), pairs_(pairs),
      ws_(workspace), partial_((pairs.size() + kReductionBlock - 1) / kReductionBlock) {
  team_ = threaded && partial_.size() > 1;
  // The workspace is set up for the team the run is expected to have, before it: doing it on
  // one thread of the run cost a barrier every step (the threads reached their rows about 1 µs
  // later on two threads at N = 10,000). run() redoes it in the rare case an OpenMP runtime
  // gives another size (nested, or a thread limit); nt is the same on every thread, so either
  // all threads meet its barriers or none does.
  team_size_ = team_ ? omp_get_max_threads() : 1;
  marks_kept_ = prepare_workspace(ws_, pairs_, particles_.size(), partial_.size(), team_size_);
}

void ContactPassTeam::run(int t, int nt) {
  if (!team_) {
    if (t > 0) return;
    nt = 1;
  }
  PairTable& pairs = pairs_;
  ForceWorkspace& ws = ws_;
  Particles& particles = particles_;
  const std::size_t rows = pairs.size(), n = particles.size(), blocks = partial_.size();
  std::vector<ForcePassResult>& partial = partial_;
  // On each thread: in its own cache. The first of two threads may read its copy of the state.
  const Pass c = [&] {
    Pass own = make_pass(model_, adhesion_on_, particles, cell_, dt_);
    if (nt == 2 && t == 0 && ws.mirror.on && ws.mirror.x.size() == n) {  // its copy of the state (StateMirror)
      own.x = ws.mirror.x.data();
      own.v = ws.mirror.v.data();
      own.w = ws.mirror.w.data();
    }
    return own;
  }();
  Vec3* F = particles.force.data();
  Vec3* T = particles.torque.data();
  const std::uint32_t* offset = pairs.particle_offset.data();
  const std::uint32_t* entry = pairs.entry.data();
  std::atomic<int>& first_done = first_done_;
  std::atomic<int>& cross_zeroed = cross_zeroed_;
  int& team = team_size_;
  bool& marks_kept = marks_kept_;
  // The threads may come from an OpenMP region or a WorkerTeam: barriers of the pass's own
  // (TeamBarrier), no OpenMP construct.
  TeamBarrier& barrier = barrier_;
  if (nt != team) {
    barrier.arrive_and_wait(nt);  // every thread has read `team` before thread 0 changes it
    if (t == 0) {
      team = nt;
      marks_kept = prepare_workspace(ws, pairs, n, blocks, nt);
    }
    barrier.arrive_and_wait(nt);
  }
  // The second thread's first block and its blocks' count (two threads).
  const std::size_t second_begin = team_share(blocks, 2, 1).first, second_blocks = blocks - second_begin;
  // The first thread's sums for the second's particles staged (StagedSums): with its copy of
  // the state, on the same two threads as the integrator (Simulation::step).
  const bool staged = nt == 2 && ws.mirror.on;
  // Zero the resultants; mark those whose rows all fall to one thread, and which thread adds
  // to which resultant (ForceWorkspace::adders).
  //
  // On two threads, a particle with rows on both gets the first thread's rows first in row
  // order, then the second's. Where the first thread is done with them well before the second
  // reaches its own (the particles at the periodic wrap: the first thread's first rows, the
  // second's last), the second thread continues the first's sum in particles.force/torque,
  // which is the row-order sum the gather would give; it starts that block only once the first
  // thread has done the blocks it waits for (first_done, release/acquire). For the rest (at the
  // boundary between the threads) the thread of their first rows sums those, a prefix of the
  // row-order sum, and the integrator adds the other rows to it: it reads one resultant the
  // other thread wrote instead of that thread's rows (on two threads at N = 10,000, 428
  // particles and 2,882 rows; 25.5 against 26.5 ns per particle-step).
  //
  // The marks and the second thread's waits depend only on the rows' identity and the team,
  // so they are kept until either changes (ForceWorkspace::marks_version); most steps only
  // zero. (Recomputing them every step cost 4 % of a two-thread step at N = 10,000.)
  if (marks_kept) {
    // Each thread the resultants of the particles it advances (their lines are in its cache),
    // first those an earlier thread adds to; it publishes that (cross_zeroed) and goes on with
    // the rest; a thread waits for the others' cross runs before its rows (not for all of
    // their zeroing: a barrier).
    auto zero = [&](const std::vector<std::pair<std::uint32_t, std::uint32_t>>& runs) {
      for (const auto& [first, last] : runs)
        for (std::size_t k = first; k < last; ++k) {
          F[k] = {};
          T[k] = {};
        }
    };
    // Staged, no thread adds to another's lines: the second thread starts the sums the first
    // hands over from those (their lines need no zeroing), and the first need not wait.
    const std::size_t u = static_cast<std::size_t>(t);
    if (!staged) zero(ws.cross_zero[u]);
    if (t > 0) cross_zeroed.fetch_add(1, std::memory_order_release);
    zero(ws.own_zero[u]);
    if (t + 1 < nt && !staged)  // the last thread adds to no other thread's particles
      spin_until_at_least(cross_zeroed, nt - 1);
  } else if (nt > 1) {
    const int* owner = ws.block_owner.data();
    std::uint8_t* summed = ws.summed.data();
    std::uint8_t* adders = ws.adders.data();
    std::uint32_t* gather_from = ws.gather_from.data();
    std::vector<int>& wait = ws.wait_scratch[t];
    wait.assign(nt == 2 ? second_blocks : 0, 0);
    const std::size_t second_first = nt == 2 ? advance_share(pairs, n, 2, 1).first : n;
    for (std::size_t k = n * static_cast<std::size_t>(t) / static_cast<std::size_t>(nt),
                     k_end = n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(nt);
         k < k_end; ++k) {
      F[k] = {};
      T[k] = {};
      const std::uint32_t e0 = offset[k], e1 = offset[k + 1];
      if (e0 == e1) {
        summed[k] = 1;
        adders[k] = 0;
        continue;
      }
      const int first_owner = owner[(entry[e0] >> 1) / kReductionBlock];
      adders[k] = thread_bit(first_owner);
      summed[k] = adders[k] != 0 && first_owner == owner[(entry[e1 - 1] >> 1) / kReductionBlock];
      if (summed[k]) {
        // Two threads: a particle of the second thread's share whose every row is the first's
        // is left to the integrator with nothing to add (it starts from the first thread's sum,
        // which the first thread stages: StagedSums).
        if (first_owner == 0 && k >= second_first) {
          summed[k] = 0;
          gather_from[k] = e1;
        }
        continue;
      }
      std::uint32_t e = e0;  // the first of its rows on another thread
      if (adders[k])
        while (owner[(entry[e] >> 1) / kReductionBlock] == first_owner) ++e;
      gather_from[k] = e;
      if (nt != 2) continue;
      const std::size_t last_first = (entry[e - 1] >> 1) / kReductionBlock;  // on the first thread
      const std::size_t first_second = (entry[e] >> 1) / kReductionBlock - second_begin;  // its index there
      // Done with last_first after last_first + 1 blocks; the second thread has done
      // first_second blocks when it starts this one: one block of slack.
      if (last_first + 2 <= first_second) {
        summed[k] = 1;
        adders[k] = thread_bit(0) | thread_bit(1);
        wait[first_second] = std::max(wait[first_second], static_cast<int>(last_first) + 1);
      }
    }
    list_remote(ws, pairs, n, blocks, nt, t);
    barrier.arrive_and_wait(nt);  // every thread's marks and waits, before they are merged
    if (t == 0) {
      if (nt == 2) {
        ws.wait_for_first.assign(second_blocks, 0);
        for (int u = 0; u < nt; ++u)
          for (std::size_t b = 0; b < second_blocks; ++b)
            ws.wait_for_first[b] = std::max(ws.wait_for_first[b], ws.wait_scratch[u][b]);
      }
      ws.unsummed.clear();
      for (std::size_t k = 0; k < n; ++k)
        if (!summed[k]) ws.unsummed.push_back(static_cast<std::uint32_t>(k));
      list_zero_runs(ws, pairs, n, nt);
      // Two threads: per particle block, the first thread's last block whose rows touch one of
      // its particles (AdvanceTeam::run_early); per group of 8, whether the first thread reads
      // one of them (StateMirror::groups); its staged sums (StagedSums). One walk of its lists.
      ws.last_reader.assign((n + kParticleBlock - 1) / kParticleBlock, -1);
      ws.mirror.groups.assign(nt == 2 ? (n + 7) / 8 : 0, 0);
      if (nt == 2) derive_first_thread_reach(ws, pairs, n, second_begin, second_first);
    }
    barrier.arrive_and_wait(nt);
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
  const double t0 = omp_get_wtime();
  const auto [b0, b1] = team_share(blocks, nt, t);
  StagedSums* stage = staged && t == 0 ? &ws.staged : nullptr;  // where the first thread sums the second's particles
  for (std::size_t b = b0; b < b1; ++b) {
    if (nt == 2 && t == 1) {
      const int need = ws.wait_for_first[b - second_begin];
      spin_until_at_least(first_done, need);
      if (staged)  // the sums it continues in this block: from the first thread's, handed over
        for (const std::uint32_t s : ws.staged.take_over_before[b - second_begin]) {
          const StagedSlot& from = ws.staged.mail[s];
          const std::uint32_t k = ws.staged.particles[s];
          F[k] = from.force_sum();
          T[k] = from.torque_sum();
        }
    }
    if (nt > 1) read_remote(c, ws.remote[b]);
    ForcePassResult acc;
    const std::size_t begin = b * kReductionBlock, end = std::min(rows, (b + 1) * kReductionBlock);
    if (stage)
      run_block<true>(c, pairs, begin, end, active.data(), branch.data(), lost.data(), acc, ws.adders.data(), thread_bit(t), F,
                      T, stage);
    else
      run_block<false>(c, pairs, begin, end, active.data(), branch.data(), lost.data(), acc,
                       nt > 1 ? ws.adders.data() : nullptr, thread_bit(t), F, T);
    partial[b] = acc;
    if (stage) hand_over(*stage, stage->hand_over_after[b]);
    if (nt == 2 && t == 0) first_done.store(static_cast<int>(b - b0 + 1), std::memory_order_release);
  }
  ws.rows_seconds[t] = omp_get_wtime() - t0;
}

ForcePassResult ContactPassTeam::result() const { return reduce(partial_); }

void ContactPassTeam::finish() {
  ws_.marks_version = team_size_ > 1 ? pairs_.gather_version : 0;
  ws_.marks_threads = team_size_;
}

ForcePassResult compute_contact_forces(const ContactModel& model, bool adhesion_on,
                                       Particles& particles, const PeriodicCell& cell, double dt,
                                       PairTable& pairs, bool threaded, ForceWorkspace& ws) {
  ContactPassTeam pass(model, adhesion_on, particles, cell, dt, pairs, threaded, ws);
  run_on_team(pass.team(), [&](int t, int nt) { pass.run(t, nt); });
  pass.finish();
  return pass.result();
}

}  // namespace grainfit
