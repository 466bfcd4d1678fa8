#pragma once
// Conversions between logarithmic and engineering (conventional) compressive strains, in %.
//
// The DEM cell integrates logarithmic strains, eps_log = -ln(L/L0); laboratory curves give
// engineering ones, eps_eng = (L0 - L)/L0. Hence eps_log = -ln(1 - eps_eng). The same relation
// holds for the volumetric strain with V in place of L, so one pair of functions serves both.
// Soil mechanics signs: compression (contraction) positive, dilation negative.
#include <string_view>

#include "grainfit/calibrate/curves.hpp"

namespace grainfit::calibrate {

/// A logarithmic strain in % expressed in measure m, in %: engineering = 100·(1 − exp(−ε_log/100));
/// log: unchanged. NaN stays NaN.
double to_measure_pct(double log_strain_pct, StrainMeasure m);

/// The inverse: a strain in % of measure m as a logarithmic strain in %, −100·ln(1 − ε/100) for
/// engineering. NaN for an engineering strain >= 100 % (a sample compressed to nothing).
double log_from_measure_pct(double strain_pct, StrainMeasure m);

/// "log" or "engineering", the words a grainfit CSV's '# strain:' metadata uses.
std::string_view measure_name(StrainMeasure m);

}  // namespace grainfit::calibrate
