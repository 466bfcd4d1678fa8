#pragma once
// The densities a group's preparation can reach (§3.3, Fig. 7), and the knob that reaches a
// given density. n0(σA) is not monotonic: past a threshold the adhesive sample collapses when
// the adhesion is removed (Fig. 7a: near σA/Pc = 1 in the paper, 1.5–2 at grainfit's default
// compaction rate). So the reachable range is measured with compaction-only runs, and the knob's
// adhesion end σA,max is put where n0 peaks: on [−1, k(σA,max)] n0 rises with k, and a density
// can be inverted.
#include <string>
#include <vector>

#include "grainfit/calibrate/config.hpp"
#include "grainfit/calibrate/evaluator.hpp"

namespace grainfit::calibrate {

struct ReachablePoint {
  double sigmaA_kPa = 0, phi_c_comp_deg = 0;  ///< the preparation
  double n0 = 0;                              ///< porosity after the release
  bool ok = false;
};

struct ReachableDensity {
  double Pc_kPa = 0;
  double phi_c_deg = 0;                  ///< the contact friction the scan used
  std::vector<ReachablePoint> points;    ///< densest preparation (most lubricated) first
  double n_min = std::nan(""), n_max = std::nan("");  ///< densest and loosest n0 reached
  double sigmaA_at_n_max_kPa = 0;        ///< where n0 peaks (0: adhesion makes nothing looser)
  bool collapse = false;                 ///< n0 falls again beyond that σA
  double n_at_largest_sigmaA = std::nan("");
};

/// Compaction-only runs that map a group's reachable densities at its reference pressure.
std::vector<EvalRequest> reachable_scan(const CalibrationConfig& c, const DensityGroup& g, const LabTest& at,
                                        const Params& p, std::uint64_t seed);

/// Summarises the scan's results (in the order reachable_scan made them).
ReachableDensity summarise_scan(const std::vector<EvalRequest>& scan, const std::vector<EvalResult>& results,
                                double phi_c_deg);

/// The group's knob: σA,max where n0 peaks, the range its preparation kind allows.
DensityKnob knob_for_group(const CalibrationConfig& c, const DensityGroup& g, const ReachableDensity& r);

/// The knob value of a scan point under `knob` (σA/σA,max, or −(φc − φc,comp)/(φc − φc,comp,min)).
double knob_of_point(const DensityKnob& knob, const ReachablePoint& p, double phi_c_deg);

/// The n0 a group should have, from its density measure: its tests' n0 (porosity), or its Dr
/// mapped onto the scan's range in void ratio, e = e_max − Dr·(e_max − e_min). NaN when the
/// group's tests give neither.
double density_target_n0(const CalibrationConfig& c, const DensityGroup& g, const ReachableDensity& r);

/// The model's relative density (%) of a porosity on the scan's range.
double model_relative_density_pct(const ReachableDensity& r, double n0);

/// "" when n0 lies in the reachable range; else what is reachable and which setting would reach it.
std::string reachability_problem(const CalibrationConfig& c, const DensityGroup& g, const ReachableDensity& r,
                                 double n0_target);

/// The knob where the scan's n0, made monotonic along the rising branch, equals the target
/// (piecewise linear, clamped to the knob's range).
double knob_for_n0(const DensityKnob& knob, const ReachableDensity& r, double n0_target);

}  // namespace grainfit::calibrate
