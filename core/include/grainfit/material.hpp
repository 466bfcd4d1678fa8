#pragma once
// Contact parameters of the paper's law (eqs. 1-8) and the stiffness scaling of eq. 5.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <type_traits>

#include "grainfit/status.hpp"

namespace grainfit {

struct ContactModel {
  /// Pa, stiffness modulus Ec of eq. 5 (Kn = 2·Ec·R1R2/(R1+R2)). Table 1 cases 2-4: 3e8.
  double Ec_Pa = 3e8;
  /// Shear stiffness ratio αs = Ks/Kn (eq. 5).
  double alpha_s = 0.8;
  /// Rolling stiffness coefficient αr (Kr = αr·R1R2·Ks, eq. 5). 0 switches rolling off.
  double alpha_r = 1.25;
  /// Rolling friction coefficient ηr (|Mr| ≤ |Fn|·ηr·min(R1,R2), eq. 3).
  double eta_r = 0.1;
  /// rad, contact friction angle φc (eq. 2).
  double friction_angle_rad = 30.0 * std::numbers::pi / 180.0;
  /// Pa, adhesive stress σA (eq. 6) given to contacts that form while adhesion is switched on.
  double sigmaA_Pa = 0.0;
  /// A contact whose adhesion fails in shear (|Fs| beyond eq. 8) loses its adhesion, as YADE's
  /// "fragile" CohFrictPhys does (the reference twin was made that way).
  bool fragile_adhesion = true;
  /// Twisting stiffness coefficient αtw (Ktw = αtw·R1R2·Kn, appendix). 0: no twisting (default).
  double alpha_tw = 0.0;
  /// Twisting friction ηtw (|Mtw| ≤ |Fn|·ηtw·min(R1,R2)); negative: elastic twisting.
  double eta_tw = -1.0;

  bool rolling() const { return alpha_r > 0.0; }
  bool twisting() const { return alpha_tw > 0.0; }
  double tan_friction() const { return std::tan(friction_angle_rad); }
  /// Names the first field out of range, with its value and the allowed range.
  Status validate() const;
};

/// Stiffnesses and strengths of one contact, eqs. 3, 5, 6 and the appendix. `T` is double, or
/// a lane type of the vectorised contact pass (eight contacts at once, forces.cpp): the time step
/// and the law take their constants from this one function.
template <class T>
struct ContactStiffnessT {
  T kn;          ///< N/m
  T ks;          ///< N/m
  T kr;          ///< N·m/rad
  T ktw;         ///< N·m/rad
  T roll_arm;    ///< m, ηr·min(R1,R2)
  T twist_arm;   ///< m, ηtw·min(R1,R2); −1 when twisting is elastic (ηtw < 0)
  T adhesion;    ///< N, FnA = FsA = σA·min(R1,R2)²
};
using ContactStiffness = ContactStiffnessT<double>;

/// Only products and one division: nothing here can be contracted into an FMA, so every lane
/// type gets the same bits.
template <class T>
inline ContactStiffnessT<T> contact_stiffness(const ContactModel& m, T r1, std::type_identity_t<T> r2) {
  using std::min;
  const T rmin = min(r1, r2);
  ContactStiffnessT<T> s;
  s.kn = 2.0 * m.Ec_Pa * r1 * r2 / (r1 + r2);  // eq. 5
  s.ks = m.alpha_s * s.kn;                      // eq. 5
  s.kr = m.alpha_r * r1 * r2 * s.ks;            // eq. 5
  s.ktw = m.alpha_tw * r1 * r2 * s.kn;          // appendix, Ktw = αtw·r²·Kn
  s.roll_arm = m.eta_r * rmin;                  // eq. 3
  if (m.eta_tw >= 0.0) s.twist_arm = m.eta_tw * rmin;  // appendix
  else s.twist_arm = T(-1.0);
  s.adhesion = m.sigmaA_Pa * rmin * rmin;       // eq. 6
  return s;
}

constexpr double deg_to_rad(double deg) { return deg * std::numbers::pi / 180.0; }
constexpr double rad_to_deg(double rad) { return rad * 180.0 / std::numbers::pi; }

}  // namespace grainfit
