// The eight-wide contact law (AVX-512, forces.cpp) against the one-contact-at-a-time law on the
// same batches: forces, torques, history, adhesion and lost contacts must agree bit for bit, on
// random contacts that cover every branch of eqs. 1-8 (new, touching, Coulomb slip, rolling
// limit, adhesive in tension, adhesion broken in shear, separating) and the appendix's twisting.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "grainfit/contact_law_simd.hpp"
#include "test_util.hpp"

namespace grainfit {
namespace {

// One contact's inputs, kept outside the batch so that both paths start from the same values.
struct Contact {
  double bx, by, bz, ri, rj, dv[3], wi[3], wj[3], fs[3], mr[3], mt;
  bool adhesive;
};

// A random unit vector and a random vector orthogonal to it.
Vec3 unit(std::mt19937_64& g) {
  std::normal_distribution<double> n01;
  Vec3 v{n01(g), n01(g), n01(g)};
  return (1.0 / norm(v)) * v;
}

std::vector<Contact> random_contacts(const ContactModel& m, std::size_t count, std::uint64_t seed) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> n01;
  const double tan_phi = m.tan_friction();
  std::vector<Contact> out;
  for (std::size_t k = 0; k < count; ++k) {
    Contact c{};
    c.ri = 1e-3 * (0.7 + 0.6 * u01(g));
    c.rj = 1e-3 * (0.7 + 0.6 * u01(g));
    const double rsum = c.ri + c.rj;
    const ContactStiffness st = contact_stiffness(m, c.ri, c.rj);
    // Overlap: compressed (most), slightly apart (within or beyond the adhesion), far apart.
    const double pick = u01(g);
    double overlap;
    if (pick < 0.55) overlap = rsum * 5e-3 * u01(g);
    else if (pick < 0.85) overlap = -2.0 * (st.adhesion / st.kn) * u01(g);
    else overlap = -rsum * 1e-2 * u01(g);
    const Vec3 n = unit(g);
    const Vec3 d = (rsum - overlap) * n;
    c.bx = d.x;
    c.by = d.y;
    c.bz = d.z;
    for (int a = 0; a < 3; ++a) {
      c.dv[a] = (u01(g) < 0.2 ? 1.0 : 1e-3) * n01(g);  // some fast enough to slip in one step
      c.wi[a] = 2.0 * n01(g);
      c.wj[a] = 2.0 * n01(g);
    }
    c.adhesive = u01(g) < 0.5;
    if (u01(g) < 0.15) {  // a new contact: no history
      out.push_back(c);
      continue;
    }
    // History near its limits: below (elastic) or above (slip / rolling limit this step),
    // roughly tangential (the carry projects it).
    const double fn = std::abs(st.kn * overlap);
    const Vec3 t = unit(g) + 0.01 * n;
    const Vec3 fs = (2.0 * u01(g) * (fn * tan_phi + (c.adhesive ? st.adhesion : 0.0))) * (t - dot(t, n) * n);
    const Vec3 s = unit(g);
    const Vec3 mr = (2.0 * u01(g) * fn * st.roll_arm) * (s - dot(s, n) * n);
    c.fs[0] = fs.x, c.fs[1] = fs.y, c.fs[2] = fs.z;
    c.mr[0] = mr.x, c.mr[1] = mr.y, c.mr[2] = mr.z;
    c.mt = (u01(g) - 0.5) * fn * 1e-4;
    out.push_back(c);
  }
  // A failed contact (NaN velocity): both paths must treat it alike.
  out[count / 2].dv[0] = std::numeric_limits<double>::quiet_NaN();
  return out;
}

// The results of one path, contact by contact.
struct Result {
  std::vector<double> values;  // per contact: history, forces, torques, kn, (n·d)², δn/rmin
  std::vector<bool> holds, adhesive;
};

Result run(const ContactBatchSetup& setup, const std::vector<Contact>& contacts, std::size_t chunk, bool wide) {
  Result r;
  std::vector<double> bx(contacts.size()), by(contacts.size()), bz(contacts.size());
  for (std::size_t k = 0; k < contacts.size(); ++k) {
    bx[k] = contacts[k].bx;
    by[k] = contacts[k].by;
    bz[k] = contacts[k].bz;
  }
  ContactBatch b;
  for (std::size_t q0 = 0; q0 < contacts.size(); q0 += chunk) {
    const std::size_t m = std::min(chunk, contacts.size() - q0);
    b.bx = bx.data() + q0;
    b.by = by.data() + q0;
    b.bz = bz.data() + q0;
    for (auto& x : b.adhesive) x = 0;
    for (auto& x : b.holds) x = 0;
    for (std::size_t k = 0; k < m; ++k) {
      const Contact& c = contacts[q0 + k];
      b.ri[k] = c.ri, b.rj[k] = c.rj;
      b.dvx[k] = c.dv[0], b.dvy[k] = c.dv[1], b.dvz[k] = c.dv[2];
      b.wix[k] = c.wi[0], b.wiy[k] = c.wi[1], b.wiz[k] = c.wi[2];
      b.wjx[k] = c.wj[0], b.wjy[k] = c.wj[1], b.wjz[k] = c.wj[2];
      b.fsx[k] = c.fs[0], b.fsy[k] = c.fs[1], b.fsz[k] = c.fs[2];
      b.mrx[k] = c.mr[0], b.mry[k] = c.mr[1], b.mrz[k] = c.mr[2];
      b.mt[k] = c.mt;
      ContactBatch::set_bit(b.adhesive, k, c.adhesive);
    }
    if (wide) contact_law_batch(setup, b, m);
    else contact_law_batch_scalar(setup, b, m);
    for (std::size_t k = 0; k < m; ++k) {
      for (const double* a : {b.fsx, b.fsy, b.fsz, b.mrx, b.mry, b.mrz, b.mt, b.fx, b.fy, b.fz, b.tix, b.tiy, b.tiz,
                              b.tjx, b.tjy, b.tjz, b.kn, b.nd2x, b.nd2y, b.nd2z, b.overlap_ratio})
        r.values.push_back(a[k]);
      r.holds.push_back(b.bit(b.holds, k));
      r.adhesive.push_back(b.bit(b.adhesive, k));
    }
  }
  return r;
}

bool same_bits(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);  // NaN payloads may differ
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

void expect_paths_agree(const ContactModel& model, std::uint64_t seed) {
  const std::vector<Contact> contacts = random_contacts(model, 500, seed);
  const ContactBatchSetup setup = make_batch_setup(model, Vec3{1e-2, -2e-2, 5e-3}, 1e-6);
  // Chunk sizes: full batches, and ones that leave 1-7 contacts to the scalar remainder.
  for (std::size_t chunk : {ContactBatch::kCapacity, std::size_t{61}, std::size_t{13}, std::size_t{3}}) {
    const Result wide = run(setup, contacts, chunk, true);
    const Result one = run(setup, contacts, chunk, false);
    ASSERT_EQ(wide.values.size(), one.values.size());
    const std::size_t per = wide.values.size() / contacts.size();
    std::size_t mismatches = 0;
    for (std::size_t k = 0; k < wide.values.size(); ++k)
      if (!same_bits(wide.values[k], one.values[k])) {
        if (++mismatches <= 5)
          ADD_FAILURE() << "chunk " << chunk << " contact " << k / per << " value " << k % per << ": "
                        << wide.values[k] << " vs " << one.values[k];
      }
    EXPECT_EQ(mismatches, 0u);
    EXPECT_EQ(wide.holds, one.holds) << "chunk " << chunk;
    EXPECT_EQ(wide.adhesive, one.adhesive) << "chunk " << chunk;
  }

  // Every branch was taken (counted on the scalar results of full batches).
  const Result r = run(setup, contacts, ContactBatch::kCapacity, false);
  const std::size_t per = r.values.size() / contacts.size();
  const double tan_phi = model.tan_friction();
  std::size_t lost = 0, broken = 0, tension = 0, slip = 0, rolling_limit = 0, fresh = 0;
  for (std::size_t k = 0; k < contacts.size(); ++k) {
    const Contact& c = contacts[k];
    const double* v = &r.values[k * per];
    if (c.fs[0] == 0.0 && c.fs[1] == 0.0 && c.fs[2] == 0.0) ++fresh;
    if (!r.holds[k]) { ++lost; continue; }
    if (c.adhesive && !r.adhesive[k]) ++broken;
    const ContactStiffness st = contact_stiffness(model, c.ri, c.rj);
    const double overlap = v[20] * std::min(c.ri, c.rj);
    const double fn = st.kn * overlap;
    if (overlap < 0.0) ++tension;
    const double fs = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const double fs_max = std::max(0.0, fn * tan_phi + (r.adhesive[k] ? st.adhesion : 0.0));
    if (fs_max > 0.0 && std::abs(fs / fs_max - 1.0) < 1e-9) ++slip;
    const double mr = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5]);
    const double mr_max = std::abs(fn) * st.roll_arm;
    if (model.rolling() && mr_max > 0.0 && std::abs(mr / mr_max - 1.0) < 1e-9) ++rolling_limit;
  }
  EXPECT_GT(lost, 10u);
  EXPECT_GT(tension, 10u);
  EXPECT_GT(slip, 20u);
  EXPECT_GT(fresh, 20u);
  if (model.rolling()) {
    EXPECT_GT(rolling_limit, 20u);
  }
  if (model.fragile_adhesion) {
    EXPECT_GT(broken, 5u);
  }
  std::printf("eight-wide path: %s; lost %zu, in tension %zu, slipping %zu, rolling limit %zu, bonds broken %zu, new %zu\n",
              contact_law_batch_is_vectorised() ? "yes" : "no (this build)", lost, tension, slip, rolling_limit, broken,
              fresh);
}

ContactModel adhesive_table2() {
  ContactModel m = testing::table2_model();
  m.sigmaA_Pa = 1e5;  // FnA ~ 0.1 N at R = 1 mm, comparable with Fn at δn/R ~ 1e-3
  return m;
}

TEST(ContactLawSimd, EightWideMatchesScalarBitForBitTable2Adhesive) { expect_paths_agree(adhesive_table2(), 1); }

TEST(ContactLawSimd, EightWideMatchesScalarBitForBitDurableAdhesion) {
  ContactModel m = adhesive_table2();
  m.fragile_adhesion = false;
  expect_paths_agree(m, 2);
}

TEST(ContactLawSimd, EightWideMatchesScalarBitForBitTwistingAndNoRolling) {
  ContactModel m = adhesive_table2();
  m.alpha_tw = 0.5;
  m.eta_tw = 0.1;
  expect_paths_agree(m, 3);
  m.alpha_r = 0.0;  // rolling resistance off
  m.eta_tw = -1.0;  // elastic twisting
  expect_paths_agree(m, 4);
}

}  // namespace
}  // namespace grainfit
