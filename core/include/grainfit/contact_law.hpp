#pragma once
// The paper's contact law (eqs. 1-8, appendix for twisting) as pure functions of the contact's
// parameters, its current geometry and relative motion, and its stored history. Nothing here
// knows about particles, cells or threads, so the two-sphere tests exercise exactly the code
// the simulation runs.
#include <algorithm>
#include <cmath>

#include "grainfit/vec3.hpp"

namespace grainfit {

/// Per-contact constants (from ContactModel and the two radii, see contact_stiffness()).
struct ContactLawParams {
  double kn = 0;         ///< N/m, eq. 5
  double ks = 0;         ///< N/m, eq. 5
  double kr = 0;         ///< N·m/rad, eq. 5; 0 = no rolling resistance
  double ktw = 0;        ///< N·m/rad, appendix; 0 = no twisting resistance
  double tan_phi = 0;    ///< tan φc, eq. 2
  double roll_arm = 0;   ///< m, ηr·min(R1,R2), eq. 3
  double twist_arm = -1; ///< m, ηtw·min(R1,R2); negative: elastic twisting
  double adhesion = 0;   ///< N, FnA = FsA = σA·min(R1,R2)², eq. 6 (used only on adhesive contacts)
  bool fragile = true;   ///< adhesion is lost when the adhesive contact slides
};

/// Where the two spheres are now. Sphere 1 is at the origin of the normal.
struct ContactGeometry {
  Vec3 normal;        ///< unit vector from centre 1 to centre 2
  double overlap = 0; ///< m, δn = R1 + R2 − |x2 − x1| (negative when apart, eq. 1)
  double arm1 = 0;    ///< m, centre 1 to the contact point (R1 − δn/2)
  double arm2 = 0;    ///< m, centre 2 to the contact point (R2 − δn/2)
};

/// How sphere 2 moves relative to sphere 1 over the step.
struct RelativeMotion {
  Vec3 contact_velocity;  ///< m/s, velocity of 2's surface relative to 1's at the contact point
  Vec3 relative_spin;     ///< rad/s, ω2 − ω1 (eq. 4)
  Vec3 mean_spin;         ///< rad/s, (ω1 + ω2)/2: the rigid rotation carried by the contact frame
};

/// What a contact remembers between steps (incremental law).
struct ContactState {
  Vec3 shear_force;             ///< N, Fs (eq. 2), in the tangent plane
  Vec3 rolling_moment;          ///< N·m, Mr (eq. 3), in the tangent plane, acting on sphere 2
  double twisting_moment = 0;   ///< N·m, along the normal, acting on sphere 2
  bool adhesive = false;        ///< the contact resists tension up to FnA (eqs. 6-8)
};

/// Forces and moments the contact applies this step.
struct ContactForces {
  Vec3 force_on_2;   ///< N; sphere 1 receives the opposite
  Vec3 torque_on_1;  ///< N·m about centre 1
  Vec3 torque_on_2;  ///< N·m about centre 2
  double normal_force = 0;  ///< N, Fn (compression positive)
};

/// Carries a stored tangential vector into the new tangent plane: it turns with the normal
/// (tilt) and with the pair's mean spin about the normal (twist), and keeps its magnitude, so
/// that a rigid rotation of a loaded pair changes neither |Fs| nor |Mr|.
/// Projection shrinks the magnitude by sqrt(1 − x), x = (v·n)²/|v|², and the first-order twist
/// grows it by sqrt(1 + a²); both are restored with their series to third order, exact to
/// round-off for the small per-step angles of a stable run (x, a² ~ 1e-10), at one division.
[[gnu::always_inline]] inline Vec3 carry_into_tangent_plane(Vec3 v, const Vec3& n, double twist_angle) {
  const double magnitude2 = norm2(v);
  if (magnitude2 == 0.0) return v;
  const double vn = dot(v, n);
  v -= vn * n;                          // tilt: project on the new plane
  v += twist_angle * cross(n, v);       // twist: rotate about n by ω̄·n·Δt (first order)
  const double x = vn * vn / magnitude2;
  const double a2 = twist_angle * twist_angle;
  const double grow = 1.0 + x * (0.5 + x * (0.375 + x * 0.3125));      // 1/sqrt(1 − x)
  const double shrink = 1.0 - a2 * (0.5 - a2 * (0.375 - a2 * 0.3125)); // 1/sqrt(1 + a²)
  return (grow * shrink) * v;
}

/// Tangential part of a vector (eq. 4).
inline Vec3 tangential(const Vec3& v, const Vec3& n) { return v - dot(v, n) * n; }

/// Advances one contact by one step. Returns false when the contact is lost (tension beyond
/// the adhesion, or an unbonded contact that separated): the caller then drops its history.
[[gnu::always_inline]] inline bool apply_contact_law(const ContactLawParams& p, const ContactGeometry& g,
                              const RelativeMotion& m, double dt, ContactState& s,
                              ContactForces& out) {
  const Vec3& n = g.normal;
  const double fn = p.kn * g.overlap;  // eq. 1, compression positive
  // Eq. 7: tension is resisted only by an adhesive contact, up to FnA.
  if (g.overlap < 0.0 && !(s.adhesive && fn >= -p.adhesion)) return false;

  // Eq. 2: incremental shear force, carried into the new tangent plane first.
  const double twist_angle = dot(m.mean_spin, n) * dt;
  Vec3 fs = carry_into_tangent_plane(s.shear_force, n, twist_angle);
  fs -= (p.ks * dt) * tangential(m.contact_velocity, n);
  // Eq. 8 (eq. 2 without adhesion): Coulomb limit.
  double fs_max = std::max(0.0, fn * p.tan_phi + (s.adhesive ? p.adhesion : 0.0));
  double fs2 = norm2(fs);
  if (fs2 > fs_max * fs_max) {
    if (s.adhesive && p.fragile) {  // the bond breaks in shear: friction alone from now on
      s.adhesive = false;
      if (fn < 0.0) return false;
      fs_max = fn * p.tan_phi;
    }
    fs *= fs2 > 0.0 ? fs_max / std::sqrt(fs2) : 0.0;
  }
  s.shear_force = fs;

  Vec3 moment{};  // rolling + twisting moment on sphere 2
  if (p.kr > 0.0) {  // eqs. 3-4
    Vec3 mr = carry_into_tangent_plane(s.rolling_moment, n, twist_angle);
    mr -= (p.kr * dt) * tangential(m.relative_spin, n);
    const double mr_max = std::abs(fn) * p.roll_arm;
    const double mr2 = norm2(mr);
    if (mr2 > mr_max * mr_max) mr *= mr_max / std::sqrt(mr2);
    s.rolling_moment = mr;
    moment = mr;
  }
  if (p.ktw > 0.0) {  // appendix, eq. 14 (incremental), optional plastic limit
    double mt = s.twisting_moment - p.ktw * dot(m.relative_spin, n) * dt;
    if (p.twist_arm >= 0.0) mt = std::clamp(mt, -std::abs(fn) * p.twist_arm, std::abs(fn) * p.twist_arm);
    s.twisting_moment = mt;
    moment += mt * n;
  }

  // Forces act at the contact point: shear gives torques on both spheres, moments are ±.
  const Vec3 nxfs = cross(n, fs);
  out.force_on_2 = fn * n + fs;
  out.torque_on_1 = -g.arm1 * nxfs - moment;
  out.torque_on_2 = -g.arm2 * nxfs + moment;
  out.normal_force = fn;
  return true;
}

}  // namespace grainfit
