#include "grainfit/forces.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "grainfit/contact_law.hpp"

namespace grainfit {
namespace {

void zero_row(PairTable& t, std::size_t r) {
  t.flags[r] = 0;
  t.shear_force[r] = {};
  t.rolling_moment[r] = {};
  t.twisting_moment[r] = 0;
  t.force_on_j[r] = {};
  t.torque[2 * r] = {};
  t.torque[2 * r + 1] = {};
}

}  // namespace

ForcePassResult compute_contact_forces(const ContactModel& model, bool adhesion_on,
                                       const Particles& particles, const PeriodicCell& cell,
                                       double dt, PairTable& pairs, bool threaded) {
  const std::size_t rows = pairs.size();
  const std::size_t blocks = (rows + kReductionBlock - 1) / kReductionBlock;
  std::vector<ForcePassResult> partial(blocks);

  const Vec3* x = particles.position.data();
  const Vec3* v = particles.velocity.data();
  const Vec3* w = particles.angular_velocity.data();
  const double* rad = particles.radius.data();
  const Vec3 L = cell.length;
  const Vec3 D = cell.velocity_gradient;
  const double two_Ec = 2.0 * model.Ec_Pa;
  const double tan_phi = model.tan_friction();
  const bool rolling = model.rolling();
  const bool twisting = model.twisting();
  const std::uint8_t new_flags = adhesion_on ? (kTouching | kAdhesive) : kTouching;

#pragma omp parallel for schedule(static) if (threaded && blocks > 1)
  for (std::size_t b = 0; b < blocks; ++b) {
    ForcePassResult acc;
    const std::size_t end = std::min(rows, (b + 1) * kReductionBlock);
    for (std::size_t r = b * kReductionBlock; r < end; ++r) {
      const std::uint32_t a = pairs.i[r], c = pairs.j[r];
      const auto im = pairs.image[r];
      const Vec3 d = x[c] - x[a] + Vec3{im[0] * L.x, im[1] * L.y, im[2] * L.z};  // branch a→c
      const double ra = rad[a], rc = rad[c];
      const double rsum = ra + rc;
      const double d2 = norm2(d);
      std::uint8_t flags = pairs.flags[r];
      if (d2 >= rsum * rsum && !(flags & kAdhesive)) {  // apart: not a contact (eq. 1)
        if (flags) {
          zero_row(pairs, r);
          ++acc.lost;
        }
        continue;
      }
      const double dist = std::sqrt(d2);
      ContactGeometry g;
      g.normal = (1.0 / dist) * d;
      g.overlap = rsum - dist;
      g.arm1 = ra - 0.5 * g.overlap;
      g.arm2 = rc - 0.5 * g.overlap;

      ContactState s;
      if (flags & kTouching) {
        s.shear_force = pairs.shear_force[r];
        s.rolling_moment = pairs.rolling_moment[r];
        if (twisting) s.twisting_moment = pairs.twisting_moment[r];
      } else {
        flags = new_flags;  // a new contact: adhesive if adhesion is on now (§3.3)
      }
      s.adhesive = flags & kAdhesive;

      ContactLawParams p;
      const double rmin = std::min(ra, rc);
      p.kn = two_Ec * ra * rc / rsum;                                 // eq. 5
      p.ks = model.alpha_s * p.kn;                                    // eq. 5
      p.kr = rolling ? model.alpha_r * ra * rc * p.ks : 0.0;          // eq. 5
      p.ktw = twisting ? model.alpha_tw * ra * rc * p.kn : 0.0;       // appendix
      p.tan_phi = tan_phi;
      p.roll_arm = model.eta_r * rmin;                                // eq. 3
      p.twist_arm = model.eta_tw >= 0.0 ? model.eta_tw * rmin : -1.0;
      p.adhesion = model.sigmaA_Pa * rmin * rmin;                     // eq. 6
      p.fragile = model.fragile_adhesion;

      // Velocity of c's surface relative to a's at the contact point, with the affine part
      // D·branch of the cell's deformation (velocities are fluctuations about it).
      RelativeMotion m;
      m.contact_velocity = v[c] - v[a] + hadamard(D, d) - cross(g.arm1 * w[a] + g.arm2 * w[c], g.normal);
      m.relative_spin = w[c] - w[a];
      m.mean_spin = 0.5 * (w[a] + w[c]);

      ContactForces f;
      if (!apply_contact_law(p, g, m, dt, s, f)) {
        zero_row(pairs, r);
        ++acc.lost;
        continue;
      }
      pairs.flags[r] = static_cast<std::uint8_t>(s.adhesive ? (flags | kAdhesive) : (flags & ~kAdhesive));
      pairs.shear_force[r] = s.shear_force;
      pairs.rolling_moment[r] = s.rolling_moment;
      if (twisting) pairs.twisting_moment[r] = s.twisting_moment;
      pairs.force_on_j[r] = f.force_on_2;
      pairs.torque[2 * r] = f.torque_on_1;
      pairs.torque[2 * r + 1] = f.torque_on_2;

      const Vec3& F = f.force_on_2;
      acc.stress_sum.xx += F.x * d.x;
      acc.stress_sum.yy += F.y * d.y;
      acc.stress_sum.zz += F.z * d.z;
      acc.stress_sum.yz += 0.5 * (F.y * d.z + F.z * d.y);
      acc.stress_sum.xz += 0.5 * (F.x * d.z + F.z * d.x);
      acc.stress_sum.xy += 0.5 * (F.x * d.y + F.y * d.x);
      const Vec3 nd = hadamard(g.normal, d);
      acc.stiffness_sum += p.kn * hadamard(nd, nd);
      acc.max_overlap_ratio = std::max(acc.max_overlap_ratio, g.overlap / rmin);
      ++acc.touching;
    }
    partial[b] = acc;
  }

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

}  // namespace grainfit
