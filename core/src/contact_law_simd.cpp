// The batch entry points of contact_law_simd.hpp: ScalarBatchLanes and Avx512Lanes
// (avx512_lanes.hpp) with the batch's loads and stores, and batch_lanes, which loads a
// contact's inputs and history from the batch, runs contact_step_lanes (eq. 1 geometry, eq. 5
// constants, relative motion, then the law) and stores the results.
#include "grainfit/contact_law_simd.hpp"

#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
// GCC 12's own AVX-512 headers trip -Wmaybe-uninitialized (_mm512_undefined_pd behind the intrinsics).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "avx512_lanes.hpp"
#include "contact_step_lanes.hpp"
#include "grainfit/contact_law.hpp"

namespace grainfit {
namespace {

// ScalarLanes with the batch's loads and stores: contact k.
struct ScalarBatchLanes : ScalarLanes {
  static V load(const double* p, std::size_t k) { return p[k]; }
  static void store(double* p, std::size_t k, V a) { p[k] = a; }
  static M load_mask(const std::uint8_t* m, std::size_t k) { return (m[k >> 3] >> (k & 7)) & 1u; }
  static void store_mask(std::uint8_t* m, std::size_t k, M a) { ContactBatch::set_bit(m, k, a); }
};

// Contacts k.. of a batch (one, or eight in lanes): contact_step_lanes on the batch's arrays.
template <class L>
[[gnu::always_inline]] inline void batch_lanes(const ContactBatchSetup& c, ContactBatch& b, std::size_t k) {
  using V = typename L::V;
  StepInput<L> p;
  p.branch = {L::load(b.bx, k), L::load(b.by, k), L::load(b.bz, k)};
  p.ri = L::load(b.ri, k);
  p.rj = L::load(b.rj, k);
  p.motion = {L::load(b.dvx, k), L::load(b.dvy, k), L::load(b.dvz, k)};
  p.spin_i = {L::load(b.wix, k), L::load(b.wiy, k), L::load(b.wiz, k)};
  p.spin_j = {L::load(b.wjx, k), L::load(b.wjy, k), L::load(b.wjz, k)};
  LawState<L> s;
  s.shear_force = {L::load(b.fsx, k), L::load(b.fsy, k), L::load(b.fsz, k)};
  s.rolling_moment = {L::load(b.mrx, k), L::load(b.mry, k), L::load(b.mrz, k)};
  s.twisting_moment = c.twisting ? L::load(b.mt, k) : V(0.0);
  s.adhesive = L::load_mask(b.adhesive, k);
  StepResult<L> r;
  contact_step_lanes<L>(c, p, s, r);

  L::store(b.fsx, k, s.shear_force.x);
  L::store(b.fsy, k, s.shear_force.y);
  L::store(b.fsz, k, s.shear_force.z);
  L::store(b.mrx, k, s.rolling_moment.x);
  L::store(b.mry, k, s.rolling_moment.y);
  L::store(b.mrz, k, s.rolling_moment.z);
  if (c.twisting) L::store(b.mt, k, s.twisting_moment);
  L::store_mask(b.adhesive, k, s.adhesive);
  L::store_mask(b.holds, k, r.holds);
  L::store(b.fx, k, r.forces.force_on_j.x);
  L::store(b.fy, k, r.forces.force_on_j.y);
  L::store(b.fz, k, r.forces.force_on_j.z);
  L::store(b.tix, k, r.forces.torque_on_i.x);
  L::store(b.tiy, k, r.forces.torque_on_i.y);
  L::store(b.tiz, k, r.forces.torque_on_i.z);
  L::store(b.tjx, k, r.forces.torque_on_j.x);
  L::store(b.tjy, k, r.forces.torque_on_j.y);
  L::store(b.tjz, k, r.forces.torque_on_j.z);
  L::store(b.kn, k, r.kn);
  L::store(b.nd2x, k, r.normal2.x);
  L::store(b.nd2y, k, r.normal2.y);
  L::store(b.nd2z, k, r.normal2.z);
  L::store(b.overlap_ratio, k, r.overlap_ratio);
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
