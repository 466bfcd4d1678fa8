#include "grainfit/integrator.hpp"

#include <omp.h>

#if defined(__SSE2__)
#include <immintrin.h>  // _mm_stream_pd (write_mirror); AVX-512 below
#endif
#if defined(__AVX512F__)
// GCC 12's own AVX-512 headers trip -Wmaybe-uninitialized (_mm512_undefined_pd in the permutes).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <algorithm>
#include <atomic>
#include <cmath>

#include "grainfit/forces.hpp"
#include "team_region.hpp"

namespace grainfit {
namespace {

// The step is written with explicit FMAs, the ones GCC had contracted the plain expressions
// into (v + (dt·m⁻¹)·F, x + dt·v, x − x_build·ratio, the dot products, the energy sum; see the
// -fdump-tree-optimized of the scalar loop this replaced), so that the eight-wide path below and
// the scalar path give the same bits and the trajectories stay those of before. Without FMA
// hardware (portable build) nothing is fused, as before.
#ifdef __FMA__
inline double fmadd(double a, double b, double c) { return std::fma(a, b, c); }    // a·b + c
inline double fnmadd(double a, double b, double c) { return std::fma(-a, b, c); }  // c − a·b
#else
inline double fmadd(double a, double b, double c) { return a * b + c; }
inline double fnmadd(double a, double b, double c) { return c - a * b; }
#endif
// |a|², z·z + (x·x + y·y) with GCC's contraction.
inline double norm2_fma(const Vec3& a) { return fmadd(a.z, a.z, fmadd(a.x, a.x, a.y * a.y)); }

// What every particle of one step shares.
struct StepConstants {
  double dt, half_dt, damping;
  bool damped;
  Vec3 factor;  // affine factor of the cell over the step
  Vec3 ratio;   // new length / length at the list build
};

// Cundall local damping: each component of the force is reduced by damping·|F| against the
// direction of motion, F_k ← F_k − damping·|F_k|·sign(v_k), with the velocity at t estimated
// as v(t − dt/2) + a·dt/2. Branch-free. Zero damping leaves F untouched (not called).
inline double damp(double f, double v, double inv_m, const StepConstants& s) {
  const double vt = fmadd(inv_m, f * s.half_dt, v);
  const double sign_v = static_cast<double>((vt > 0.0) - (vt < 0.0));
  return fnmadd(sign_v, s.damping * std::abs(f), f);
}

// The per-particle partial results of one block (particles in order).
using Partial = IntegrationResult;

// One particle: leapfrog in translation and rotation, carried with the cell. Its kinetic-energy
// term goes into acc's sum, or to *term where a block's sum is continued later (see AdvanceTeam::Lead).
inline void advance_one(std::size_t k, Particles& p, const Vec3* x_build, const StepConstants& s, Partial& acc,
                        double* term = nullptr) {
  Vec3 F = p.force[k], T = p.torque[k];
  Vec3& v = p.velocity[k];
  Vec3& w = p.angular_velocity[k];
  const double im = p.inv_mass[k], ij = p.inv_inertia[k];
  if (s.damped)
    for (int c = 0; c < 3; ++c) {
      F[c] = damp(F[c], v[c], im, s);
      T[c] = damp(T[c], w[c], ij, s);
    }
  const double dtim = s.dt * im, dtij = s.dt * ij;
  const Vec3 vk{fmadd(dtim, F.x, v.x), fmadd(dtim, F.y, v.y), fmadd(dtim, F.z, v.z)};  // v(t + dt/2)
  const Vec3 wk{fmadd(dtij, T.x, w.x), fmadd(dtij, T.y, w.y), fmadd(dtij, T.z, w.z)};
  v = vk;
  w = wk;
  Vec3& x = p.position[k];
  const Vec3 xk = hadamard(Vec3{fmadd(s.dt, vk.x, x.x), fmadd(s.dt, vk.y, x.y), fmadd(s.dt, vk.z, x.z)}, s.factor);
  x = xk;  // x(t + dt)
  const Vec3& xb = x_build[k];
  const Vec3 disp{fnmadd(xb.x, s.ratio.x, xk.x), fnmadd(xb.y, s.ratio.y, xk.y), fnmadd(xb.z, s.ratio.z, xk.z)};
  acc.max_displacement2 = std::max(acc.max_displacement2, norm2_fma(disp));
  const double v2 = norm2_fma(vk);
  acc.max_speed2 = std::max(acc.max_speed2, v2);
  // ½m·v² + ½J·ω², J = 1/ij
  const double e = fmadd(p.mass[k], v2, norm2_fma(wk) / ij);
  if (term) *term = e;
  else acc.kinetic_energy = fmadd(e, 0.5, acc.kinetic_energy);
}

#if defined(__AVX512F__) && defined(__FMA__)
// Eight particles at a time. Their Vec3s are 24 consecutive doubles, three registers, taken as
// they lie ("flat": lane e is component e % 3 of particle e / 3): every operation of the
// leapfrog is component-wise, so it runs on the flat registers with the per-particle factors
// (dt/m, dt/J) spread over their three components; only the norms need the components apart,
// and for them the three registers are transposed. Each lane runs advance_one's operations.
struct Flat {
  __m512d r[3];
};

inline Flat load_flat(const Vec3* a) {
  const double* p = &a->x;
  return {{_mm512_loadu_pd(p), _mm512_loadu_pd(p + 8), _mm512_loadu_pd(p + 16)}};
}
inline void store_flat(Vec3* a, const Flat& f) {
  double* p = &a->x;
  _mm512_storeu_pd(p, f.r[0]);
  _mm512_storeu_pd(p + 8, f.r[1]);
  _mm512_storeu_pd(p + 16, f.r[2]);
}

// Lane e of register q is particle (8q + e) / 3 of s.
struct Spread {
  __m512i idx[3];
  Spread() {
    alignas(64) long long t[24];
    for (int e = 0; e < 24; ++e) t[e] = e / 3;
    for (int q = 0; q < 3; ++q) idx[q] = _mm512_load_si512(t + 8 * q);
  }
  Flat operator()(__m512d s) const {
    return {{_mm512_permutexvar_pd(idx[0], s), _mm512_permutexvar_pd(idx[1], s), _mm512_permutexvar_pd(idx[2], s)}};
  }
};

// Component c of the eight particles, from the flat registers: lane p is element 3p + c, in
// register (3p + c) / 8. First from r[0]:r[1] (elements below 16), then from r[2].
struct Transpose {
  __m512i first[3], second[3];
  Transpose() {
    alignas(64) long long a[8], b[8];
    for (int c = 0; c < 3; ++c) {
      for (int p = 0; p < 8; ++p) {
        const int e = 3 * p + c;
        a[p] = e < 16 ? e : 0;
        b[p] = e < 16 ? p : 8 + (e - 16);
      }
      first[c] = _mm512_load_si512(a);
      second[c] = _mm512_load_si512(b);
    }
  }
  __m512d operator()(const Flat& f, int c) const {
    return _mm512_permutex2var_pd(_mm512_permutex2var_pd(f.r[0], first[c], f.r[1]), second[c], f.r[2]);
  }
  // z·z + (x·x + y·y), as norm2_fma.
  __m512d norm2(const Flat& f) const {
    const __m512d x = (*this)(f, 0), y = (*this)(f, 1), z = (*this)(f, 2);
    return _mm512_fmadd_pd(z, z, _mm512_fmadd_pd(x, x, _mm512_mul_pd(y, y)));
  }
};

// Flat pattern of a Vec3 repeated over eight particles.
inline Flat repeat(const Vec3& a) {
  alignas(64) double t[24];
  for (int e = 0; e < 24; ++e) t[e] = a[e % 3];
  return {{_mm512_load_pd(t), _mm512_load_pd(t + 8), _mm512_load_pd(t + 16)}};
}

struct Wide {
  Spread spread;
  Transpose transpose;
  Flat factor, ratio;
  __m512d dt, half_dt, damping;
  bool damped;
  explicit Wide(const StepConstants& s)
      : factor(repeat(s.factor)), ratio(repeat(s.ratio)), dt(_mm512_set1_pd(s.dt)), half_dt(_mm512_set1_pd(s.half_dt)),
        damping(_mm512_set1_pd(s.damping)), damped(s.damped) {}
};

// damp() on flat lanes: inv_m spread over the components.
inline __m512d damp8(__m512d f, __m512d v, __m512d inv_m, const Wide& c) {
  const __m512d vt = _mm512_fmadd_pd(inv_m, _mm512_mul_pd(f, c.half_dt), v);
  const __m512d zero = _mm512_setzero_pd();
  __m512d sign = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(vt, zero, _CMP_GT_OQ), zero, _mm512_set1_pd(1.0));
  sign = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(vt, zero, _CMP_LT_OQ), sign, _mm512_set1_pd(-1.0));
  const __m512d abs_f = _mm512_castsi512_pd(
      _mm512_and_epi64(_mm512_castpd_si512(f), _mm512_set1_epi64(0x7fffffffffffffffLL)));
  return _mm512_fnmadd_pd(sign, _mm512_mul_pd(c.damping, abs_f), f);
}

// Particles [k, k + 8): advance_one's operations, eight lanes wide; the energy terms are
// added to the block's sum in particle order, the maxima kept per lane (NaN skipped as by
// std::max there; see fold_lane_maxima()).
//
// kCopy (the first of two threads with its copy, `copy`): reads the state from the copy, the
// same values (its rows just read those lines, while the particles' own arrays were last
// touched a step ago), and stores the new state there as well. A template parameter, so that
// the one-thread step runs the code it had: with the source chosen inside for every eight, one
// set of six alternating rounds read 33.9 against 33.2 ns at N = 10,000, a second set no
// difference beyond the machine's noise (~0.3 ns).
template <bool kCopy>
inline void advance_eight(std::size_t k, Particles& p, const Vec3* x_build, const Wide& c, Partial& acc,
                          __m512d& max_d2, __m512d& max_v2, double* terms_out, StateMirror* copy) {
  Flat F = load_flat(&p.force[k]), T = load_flat(&p.torque[k]);
  const Flat v = load_flat(kCopy ? &copy->v[k] : &p.velocity[k]), w = load_flat(kCopy ? &copy->w[k] : &p.angular_velocity[k]);
  const __m512d im = _mm512_loadu_pd(&p.inv_mass[k]), ij = _mm512_loadu_pd(&p.inv_inertia[k]);
  const Flat dtim = c.spread(_mm512_mul_pd(c.dt, im)), dtij = c.spread(_mm512_mul_pd(c.dt, ij));
  if (c.damped) {
    const Flat im3 = c.spread(im), ij3 = c.spread(ij);
    for (int q = 0; q < 3; ++q) {
      F.r[q] = damp8(F.r[q], v.r[q], im3.r[q], c);
      T.r[q] = damp8(T.r[q], w.r[q], ij3.r[q], c);
    }
  }
  Flat vk, wk, xk, disp;
  const Flat x = load_flat(kCopy ? &copy->x[k] : &p.position[k]), xb = load_flat(x_build + k);
  for (int q = 0; q < 3; ++q) {
    vk.r[q] = _mm512_fmadd_pd(dtim.r[q], F.r[q], v.r[q]);
    wk.r[q] = _mm512_fmadd_pd(dtij.r[q], T.r[q], w.r[q]);
    xk.r[q] = _mm512_mul_pd(_mm512_fmadd_pd(c.dt, vk.r[q], x.r[q]), c.factor.r[q]);
    disp.r[q] = _mm512_fnmadd_pd(xb.r[q], c.ratio.r[q], xk.r[q]);
  }
  store_flat(&p.velocity[k], vk);
  store_flat(&p.angular_velocity[k], wk);
  store_flat(&p.position[k], xk);
  if constexpr (kCopy) {  // into its copy as well, from the registers
    store_flat(&copy->v[k], vk);
    store_flat(&copy->w[k], wk);
    store_flat(&copy->x[k], xk);
  }
  // vmaxpd returns its second operand when either is NaN: a NaN norm leaves the maximum.
  max_d2 = _mm512_max_pd(c.transpose.norm2(disp), max_d2);
  const __m512d v2 = c.transpose.norm2(vk);
  max_v2 = _mm512_max_pd(v2, max_v2);
  const __m512d e = _mm512_fmadd_pd(_mm512_loadu_pd(&p.mass[k]), v2, _mm512_div_pd(c.transpose.norm2(wk), ij));
  if (terms_out) {
    _mm512_storeu_pd(terms_out, e);
    return;
  }
  alignas(64) double terms[8];
  _mm512_store_pd(terms, e);
  for (int q = 0; q < 8; ++q) acc.kinetic_energy = fmadd(terms[q], 0.5, acc.kinetic_energy);
}

// The lane maxima into the block's: NaN never reaches them, so the order does not matter.
inline void fold_lane_maxima(Partial& acc, __m512d max_d2, __m512d max_v2) {
  alignas(64) double d[8], v[8];
  _mm512_store_pd(d, max_d2);
  _mm512_store_pd(v, max_v2);
  for (int q = 0; q < 8; ++q) {
    acc.max_displacement2 = std::max(acc.max_displacement2, d[q]);
    acc.max_speed2 = std::max(acc.max_speed2, v[q]);
  }
}
#endif

// StateMirror, after a block [begin, end) of thread t's share is advanced: the first thread's
// particles into the copy as they are (its own cache: its rows read them next; advance_eight
// stores its eights there itself, so for it [begin, end) is the rest), the second's
// that the first thread reads past the cache, so that its stores do not wait for the first
// core's copies of those lines to be invalidated (they are, as the data goes to memory).
void write_mirror(const Particles& p, StateMirror& m, int t, std::size_t begin, std::size_t end) {
  const Vec3* from[3] = {p.position.data(), p.velocity.data(), p.angular_velocity.data()};
  Vec3* to[3] = {m.x.data(), m.v.data(), m.w.data()};
  if (t == 0) {
    for (int a = 0; a < 3; ++a) std::copy(from[a] + begin, from[a] + end, to[a] + begin);
    return;
  }
  for (std::size_t g = begin / 8; g * 8 < end; ++g) {  // begin is a multiple of 8 (advance_share)
    if (!m.groups[g]) continue;
    const std::size_t g0 = g * 8, g1 = std::min(end, g0 + 8);
    for (int a = 0; a < 3; ++a) {
      const double* src = &from[a][g0].x;
      double* dst = &to[a][g0].x;  // 16-byte aligned: a Vec3 array's start, plus 192 bytes per group
      std::size_t e = 0;
#if defined(__SSE2__)
      for (; e + 2 <= 3 * (g1 - g0); e += 2) _mm_stream_pd(dst + e, _mm_loadu_pd(src + e));
#endif
      for (; e < 3 * (g1 - g0); ++e) dst[e] = src[e];
    }
  }
}

// The constants of one step, from the cell at its start (each thread forms its own).
StepConstants step_constants(const PeriodicCell& cell, double dt, double damping, const Vec3& length_at_build) {
  StepConstants s;
  s.dt = dt;
  s.half_dt = dt * 0.5;
  s.damping = damping;
  s.damped = damping > 0.0;
  s.factor = cell.affine_factor(dt);
  const Vec3 new_length = hadamard(cell.length, s.factor);
  s.ratio = {new_length.x / length_at_build.x, new_length.y / length_at_build.y, new_length.z / length_at_build.z};
  return s;
}

}  // namespace

AdvanceTeam::AdvanceTeam(Particles& particles, const PairTable& pairs, const PeriodicCell& cell, double dt,
                         double damping, const std::vector<Vec3>& position_at_build, const Vec3& length_at_build,
                         bool threaded, const ForceWorkspace* summed_by, StateMirror* mirror)
    : particles_(particles), pairs_(pairs), cell_(cell), dt_(dt), damping_(damping),
      position_at_build_(position_at_build), length_at_build_(length_at_build), summed_by_(summed_by), mirror_(mirror),
      partial_((particles.size() + kParticleBlock - 1) / kParticleBlock) {
  team_ = threaded && partial_.size() > 1;
  // ≥ the team; none (no allocation) on one thread, whose share starts at a block.
  if (team_) leads_.resize(static_cast<std::size_t>(omp_get_max_threads()));
  // Sized here, before the team: the first thread reads its entries (all 0) while the second
  // may be marking its own (run_early).
  if (team_) early_.assign(partial_.size(), 0);
}

void AdvanceTeam::run(int t, int nt) {
  if (!team_) {
    if (t > 0) return;
    nt = 1;
  }
  advance_blocks(t, nt, nullptr, nullptr, 0);
}

void AdvanceTeam::run_early(int t, int nt, const std::atomic<int>& first_done, const std::atomic<int>& stop,
                            int stop_at) {
  if (!team_ || nt != 2 || t != 1 || summed_by_ == nullptr || summed_by_->last_reader.size() != partial_.size()) return;
  advance_blocks(t, nt, &first_done, &stop, stop_at);
}

void AdvanceTeam::undo(int t) {
  if (t != 1 || early_.empty()) return;  // only the second of two threads advances early
  std::vector<Vec3>& saved = early_state();
  std::size_t q = 0;
  for (std::size_t b = 0; b < early_.size(); ++b) {
    if (!early_[b]) continue;
    const std::size_t begin = b * kParticleBlock, m = std::min(particles_.size(), begin + kParticleBlock) - begin;
    const auto from = saved.begin() + static_cast<std::ptrdiff_t>(q);
    const auto to = static_cast<std::ptrdiff_t>(begin);
    std::copy_n(from, m, particles_.position.begin() + to);
    std::copy_n(from + static_cast<std::ptrdiff_t>(m), m, particles_.velocity.begin() + to);
    std::copy_n(from + static_cast<std::ptrdiff_t>(2 * m), m, particles_.angular_velocity.begin() + to);
    q += 3 * m;
  }
}

std::vector<Vec3>& AdvanceTeam::early_state() {
  static thread_local std::vector<Vec3> saved;  // kept: a fresh one each step would be an mmap
  return saved;
}

void AdvanceTeam::advance_blocks(int t, int nt, const std::atomic<int>* first_done, const std::atomic<int>* stop,
                                 int stop_at) {
  const bool early = first_done != nullptr;
  const std::size_t n = particles_.size();
  // (Its groups are derived with the pass's marks on two threads.)
  const bool mirrored =
      nt == 2 && mirror_ != nullptr && mirror_->on && mirror_->groups.size() == (n + 7) / 8 && mirror_->x.size() == n;
  Particles& particles = particles_;
  const PairTable& pairs = pairs_;
  std::vector<Partial>& partial = partial_;
  const StepConstants s = step_constants(cell_, dt_, damping_, length_at_build_);
  const std::uint32_t* offset = pairs.particle_offset.data();
  const std::uint32_t* entry = pairs.entry.data();
  const Vec3* fj = pairs.force_on_j.data();
  const Vec3* tq = pairs.torque.data();
  const Vec3* x_build = position_at_build_.data();
  const ForceWorkspace* summed_by = summed_by_;
  const bool gather_all = summed_by == nullptr;
  const std::uint32_t* gather_from = gather_all ? nullptr : summed_by->gather_from.data();
  // The particles to complete: all of them without the pass's workspace, else those it left.
  const std::uint32_t* left_begin = gather_all ? nullptr : summed_by->unsummed.data();
  const std::uint32_t* left_end = gather_all ? nullptr : left_begin + summed_by->unsummed.size();
  // With the first thread's copy, the second thread's particles the first adds to start from
  // the sums the first thread handed over (StagedSums); the pass ran staged on the same team.
  const StagedSums* staged = !gather_all && nt == 2 && summed_by->mirror.on ? &summed_by->staged : nullptr;
#if defined(__AVX512F__) && defined(__FMA__)
  const Wide wide(s);  // on each thread: its tables in its own cache
#endif
  // Each thread advances its advance_share of the particles (the contact pass reads which
  // particles another thread advances from the same split: ForceWorkspace::remote), block by
  // block, the first and last clipped to the share. The split may cut a block: the piece that
  // starts the block sums its kinetic energy into partial[b]; a thread whose share starts inside
  // a block keeps the terms of that first piece (Lead), and they are added to partial[b] after
  // the team, thread by thread, so that every block's sum runs in particle order whatever the
  // team (the maxima do not depend on the order).
  const auto [k_first, k_last] = advance_share(pairs, n, nt, t);
  Lead* lead = nullptr;
  if (k_first % kParticleBlock != 0 && k_first < k_last) {
    lead = &leads_[static_cast<std::size_t>(t)];
    lead->block = k_first / kParticleBlock;
    lead->terms.resize(std::min(k_last, (lead->block + 1) * kParticleBlock) - k_first);
  }
  // Early (the second of two threads, after its rows, while the first finishes its own): the
  // whole blocks of its share that no row the first thread has still to do reads
  // (ForceWorkspace::last_reader: the particles of its rows, the sums it begins), each one's
  // centres, velocities and spins kept first, so that a step whose forces fail the checks can
  // put them back (undo). It stops when `stop` reaches stop_at (the first thread is done with
  // its rows); run() does the rest. The blocks' sums are the same whichever thread, and
  // whenever, advances them.
  std::vector<Vec3>* saved = nullptr;
  if (early) {
    saved = &early_state();
    saved->clear();
  }
  for (std::size_t b = k_first / kParticleBlock; b * kParticleBlock < k_last; ++b) {
    const std::size_t begin = std::max(k_first, b * kParticleBlock), end = std::min(k_last, (b + 1) * kParticleBlock);
    if (early) {
      if (stop->load(std::memory_order_relaxed) >= stop_at) break;
      const int done = first_done->load(std::memory_order_acquire);  // its reads of them come before
      if (begin != b * kParticleBlock || summed_by->last_reader[b] >= done) continue;
      const std::size_t m = end - begin, at = saved->size();
      saved->resize(at + 3 * m);  // centres, velocities, spins of the block, one copy each
      std::copy_n(particles.position.begin() + static_cast<std::ptrdiff_t>(begin), m, saved->begin() + static_cast<std::ptrdiff_t>(at));
      std::copy_n(particles.velocity.begin() + static_cast<std::ptrdiff_t>(begin), m,
                  saved->begin() + static_cast<std::ptrdiff_t>(at + m));
      std::copy_n(particles.angular_velocity.begin() + static_cast<std::ptrdiff_t>(begin), m,
                  saved->begin() + static_cast<std::ptrdiff_t>(at + 2 * m));
      early_[b] = 1;
    } else if (!early_.empty() && early_[b]) {
      continue;
    }
    double* terms = begin == k_first && lead ? lead->terms.data() : nullptr;
    // Gather in row order the resultants the contact pass did not sum (all of them without its
    // workspace); ±1 multiplications are exact, so the sum is the one a serial scatter over
    // rows would give, and the one the pass gives where it sums (forces.hpp).
    auto complete = [&](std::size_t k) {
      // From +0, or on from the prefix the pass summed (its first thread's rows, in order).
      Vec3 F{}, T{};
      std::uint32_t e = offset[k];
      if (staged) {  // every particle left to the integrator on two threads is staged
        const StagedSlot& from = staged->mail[staged->slot[k - staged->first]];
        F = from.force_sum();
        T = from.torque_sum();
        e = gather_from[k];
      } else if (!gather_all) {
        F = particles.force[k];
        T = particles.torque[k];
        e = gather_from[k];
      }
      for (; e < offset[k + 1]; ++e) {
        const std::uint32_t code = entry[e];
        const double sign = static_cast<double>(static_cast<int>(code & 1u) * 2 - 1);
        const Vec3& f = fj[code >> 1];
        F = {fmadd(sign, f.x, F.x), fmadd(sign, f.y, F.y), fmadd(sign, f.z, F.z)};
        T += tq[code];
      }
      particles.force[k] = F;
      particles.torque[k] = T;
    };
    if (gather_all) {
      for (std::size_t k = begin; k < end; ++k) complete(k);
    } else {
      for (const std::uint32_t* u = std::lower_bound(left_begin, left_end, begin); u != left_end && *u < end; ++u)
        complete(*u);
    }
    Partial acc;
    std::size_t k = begin;
#if defined(__AVX512F__) && defined(__FMA__)
    __m512d max_d2 = _mm512_setzero_pd(), max_v2 = _mm512_setzero_pd();
    StateMirror* copy_to = mirrored && t == 0 ? mirror_ : nullptr;
    if (copy_to)
      for (; k + 8 <= end; k += 8)
        advance_eight<true>(k, particles, x_build, wide, acc, max_d2, max_v2, terms ? terms + (k - begin) : nullptr, copy_to);
    else
      for (; k + 8 <= end; k += 8)
        advance_eight<false>(k, particles, x_build, wide, acc, max_d2, max_v2, terms ? terms + (k - begin) : nullptr, nullptr);
    fold_lane_maxima(acc, max_d2, max_v2);
#endif
    const std::size_t copied_until = k;  // the first thread's eights are in its copy already
    for (; k < end; ++k) advance_one(k, particles, x_build, s, acc, terms ? terms + (k - begin) : nullptr);
    if (terms) lead->maxima = acc;
    else partial[b] = acc;
    if (mirrored) write_mirror(particles, *mirror_, t, t == 0 ? copied_until : begin, end);
  }
#if defined(__SSE2__)
  if (mirrored && t == 1) _mm_sfence();  // the non-temporal stores before the team's release
#endif
}

IntegrationResult AdvanceTeam::finish() {
  std::vector<Partial>& partial = partial_;
  for (const Lead& lead : leads_) {  // threads in order: the pieces of a block in particle order
    if (lead.terms.empty()) continue;
    Partial& p = partial[lead.block];
    for (const double e : lead.terms) p.kinetic_energy = fmadd(e, 0.5, p.kinetic_energy);
    p.max_speed2 = std::max(p.max_speed2, lead.maxima.max_speed2);
    p.max_displacement2 = std::max(p.max_displacement2, lead.maxima.max_displacement2);
  }
  IntegrationResult total;
  for (const Partial& p : partial) {  // blocks in order: the same for every thread count
    total.kinetic_energy += p.kinetic_energy;
    total.max_speed2 = std::max(total.max_speed2, p.max_speed2);
    total.max_displacement2 = std::max(total.max_displacement2, p.max_displacement2);
  }
  return total;
}

IntegrationResult integrate_particles(Particles& particles, const PairTable& pairs,
                                      const PeriodicCell& cell, double dt, double damping,
                                      const std::vector<Vec3>& position_at_build,
                                      const Vec3& length_at_build, bool threaded,
                                      const ForceWorkspace* summed_by) {
  AdvanceTeam advance(particles, pairs, cell, dt, damping, position_at_build, length_at_build, threaded, summed_by);
  run_on_team(advance.team(), [&](int t, int nt) { advance.run(t, nt); });
  return advance.finish();
}

}  // namespace grainfit
