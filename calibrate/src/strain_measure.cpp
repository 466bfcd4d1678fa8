// Logarithmic <-> engineering strain (grainfit/calibrate/strain_measure.hpp).
#include "grainfit/calibrate/strain_measure.hpp"

#include <cmath>
#include <limits>

namespace grainfit::calibrate {

double to_measure_pct(double log_strain_pct, StrainMeasure m) {
  if (m == StrainMeasure::kLog) return log_strain_pct;
  // expm1 keeps full precision at small strains, where the two measures nearly coincide.
  return -100.0 * std::expm1(-log_strain_pct / 100.0);
}

double log_from_measure_pct(double strain_pct, StrainMeasure m) {
  if (m == StrainMeasure::kLog) return strain_pct;
  // An engineering strain of 100 % means zero length (or volume): no finite log strain.
  if (!(strain_pct < 100.0)) return std::numeric_limits<double>::quiet_NaN();
  return -100.0 * std::log1p(-strain_pct / 100.0);
}

std::string_view measure_name(StrainMeasure m) { return m == StrainMeasure::kLog ? "log" : "engineering"; }

}  // namespace grainfit::calibrate
