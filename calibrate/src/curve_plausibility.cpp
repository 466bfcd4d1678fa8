// Plausibility of a loaded curve's values: the checks that catch a column in the wrong unit or
// with the wrong sign, which the readers cannot see (every value is a finite number). Each rule
// is an error where the data cannot be meant for a triaxial compression test, and a warning
// where it is unusual but possible; every message names the column and what was expected.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "grainfit/calibrate/number_text.hpp"
#include "grainfit/calibrate/curves.hpp"

namespace grainfit::calibrate {

namespace {

// Axial strain below this (%) is taken as a sign error, not as the zeroing scatter of a transducer.
constexpr double kNegativeStrainTolerancePct = 0.05;
// A calibration curve must reach the peak and approach the residual state: a few % of axial
// strain. A largest strain below 1 % is a strain column written as a fraction (0.01 = 1 %).
constexpr double kMinLargestStrainPct = 1.0;
// A drained test sheared to 5 % or more changes volume by at least a few tenths of a %
// (contraction of loose sand, dilation of dense sand): |εv| < 0.1 % throughout is a fraction.
constexpr double kFractionCheckFromStrainPct = 5.0;
constexpr double kMinVolumeChangePct = 0.1;
// Drained compression at σ3: q = σ3·2 sinφ/(1 − sinφ) at the mobilised friction angle φ.
double q_over_sigma3(double phi_deg) {
  const double s = std::sin(phi_deg * M_PI / 180.0);
  return 2.0 * s / (1.0 - s);
}

}  // namespace

Status check_plausible(Curve& c) {
  const std::string& f = c.file;
  if (c.eps_a_pct.empty()) return Status::Ok();
  const auto [amin, amax] = std::minmax_element(c.eps_a_pct.begin(), c.eps_a_pct.end());
  if (*amax <= 0)
    return Status::Invalid(f + ": column eps_a_pct: every axial strain is <= 0 (largest " + number_text(*amax) +
                           " %); triaxial compression is positive in soil mechanics signs: flip the sign of the column");
  if (*amin < -kNegativeStrainTolerancePct)
    return Status::Invalid(f + ": column eps_a_pct: axial strain " + number_text(*amin) + " % at point " +
                           std::to_string(amin - c.eps_a_pct.begin() + 1) +
                           " is negative; compression is positive, and a shift of the zero by more than " +
                           number_text(kNegativeStrainTolerancePct) + " % is not a transducer's scatter");
  if (*amax < kMinLargestStrainPct)
    return Status::Invalid(f + ": column eps_a_pct reaches only " + number_text(*amax) +
                           " %; a calibration curve needs a few % of axial strain (peak and residual state). "
                           "If the column holds fractions (0.01 = 1 %), multiply it by 100");

  if (c.drained() && !c.eps_v_pct.empty() && *amax >= kFractionCheckFromStrainPct) {
    double vmax = 0;
    for (double v : c.eps_v_pct) vmax = std::max(vmax, std::abs(v));
    if (vmax < kMinVolumeChangePct)
      return Status::Invalid(f + ": column eps_v_pct: the volumetric strain never exceeds " + number_text(vmax) +
                             " % in magnitude over " + number_text(*amax) +
                             " % of axial strain; a drained test changes volume by tenths of a % or more. "
                             "If the column holds fractions (0.01 = 1 %), multiply it by 100");
  }

  if (!c.q_kPa.empty() && c.Pc_kPa > 0) {
    const auto [qmin, qmax] = std::minmax_element(c.q_kPa.begin(), c.q_kPa.end());
    const std::string pc = " (Pc_kPa " + number_text(c.Pc_kPa) + ")";
    if (*qmax <= 0)
      return Status::Invalid(f + ": column q_kPa is never positive (largest " + number_text(*qmax) +
                             " kPa); q = sigma_1 - sigma_3 grows from 0 in triaxial compression");
    if (*qmax - *qmin < 0.01 * c.Pc_kPa)
      return Status::Invalid(f + ": column q_kPa hardly changes (from " + number_text(*qmin) + " to " + number_text(*qmax) +
                             " kPa)" + pc + "; a triaxial test loads q to a large fraction of Pc. "
                             "Is q in kPa, and is it the deviator stress?");
    if (c.drained()) {
      const double ratio = *qmax / c.Pc_kPa;
      if (ratio > q_over_sigma3(60))
        return Status::Invalid(f + ": column q_kPa peaks at " + number_text(*qmax) + " kPa, " + number_text(ratio) + " times Pc" + pc +
                               ": a friction angle above 60 deg. Is q in Pa, or Pc in MPa?");
      if (ratio < q_over_sigma3(10))
        c.warnings.push_back(f + ": column q_kPa peaks at " + number_text(*qmax) + " kPa, " + number_text(ratio) + " times Pc" + pc +
                             ": a peak friction angle below 10 deg, unusual for sand; check the units of q and Pc");
    }
  }
  return Status::Ok();
}

}  // namespace grainfit::calibrate
