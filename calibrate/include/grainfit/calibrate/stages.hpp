#pragma once
// The staged calibration of §4.1 over density groups:
//  (1) ηr from the residual angles φ0 of the calibration tests whose residual window is steady
//      (φc at 30°, plain compaction);
//  (2) each group's preparation (its density knob) from the misfit of its own tests, the groups'
//      1-D problems run side by side;
//  (3) φc from the peaks of all groups together, every group held at its density meanwhile
//      (its knob re-solved with compaction-only runs), since φc moves the compaction density too;
// stages 2-3 repeated with half the spans until the changes fall below tolerances. Groups with
// no calibration test get their preparation from their density (compaction only) and are
// predicted. Each stage fits a surrogate through its DEM points (see surrogate.hpp).
#include <string>
#include <vector>

#include "grainfit/calibrate/density.hpp"
#include "grainfit/calibrate/evaluator.hpp"
#include "grainfit/calibrate/identifiability.hpp"
#include "grainfit/calibrate/metrics.hpp"
#include "grainfit/calibrate/surrogate.hpp"

namespace grainfit::calibrate {

/// One density group's outcome.
struct GroupFit {
  std::string name;
  DensityKnob knob;                 ///< its range, σA,max from the reachable scan
  double k = 0;                     ///< the fitted (or density-solved) knob
  PreparationSettings preparation;  ///< k in σA / φc,comp terms at the fitted φc
  ReachableDensity reachable;       ///< the scan at the group's reference Pc
  double n0_target = std::nan("");  ///< from the density measure (NaN when the tests give none)
  double n0_fitted = std::nan("");  ///< n0 the fitted preparation reaches (final run, reference Pc)
  std::string reach_problem;        ///< "" when the target is reachable
  bool fitted = false;              ///< true: k from the response of its calibration tests
  bool from_density = false;        ///< true: k from the porosity its tests give (model-made curves)
  Quadratic misfit_of_k;            ///< last stage-2 surrogate of the group's mean misfit
  std::vector<double> stage_k, stage_misfit;  ///< the last stage-2 points
  double bracket_lo = -1, bracket_hi = 1;     ///< the last stage-2 bracket
  /// φc coupling seen in stage 3: at fixed k, dn0/dφc (1/deg); holding n0, dk/dφc (1/deg).
  double dn0_dphi_c = std::nan(""), dk_dphi_c = std::nan("");
};

/// Stage 1's choice of tests: which residual windows are steady.
struct SteadyWindow {
  std::size_t test = 0;
  double phi_residual_deg = 0, phi_change_deg = 0, dilatancy = 0;
  bool steady = false, used = false;
};

struct CalibrationResult {
  double eta_r = 0, phi_c_deg = 30;  ///< the shared contact parameters the runs used
  std::vector<GroupFit> groups;
  std::vector<SteadyWindow> windows;
  double target_phi_residual_deg = 0;
  /// Added to φ0's noise when no window was steady: the largest φ change across the windows used.
  double unsteady_phi_uncertainty_deg = 0;
  Quadratic phi0_of_eta;                  ///< stage 1 surrogate
  std::vector<double> eta_points, phi0_points;
  /// Stage 3 (last pass): per drained calibration test, φp error = a + b·(φc − centre).
  PeakModel peak_model;
  /// dφ0/dφc over stage 3's runs (the ηr–φc coupling: ~0 when φc > 15°, §3.2).
  double dphi0_dphi_c = std::nan("");
  std::vector<EvalResult> final_runs;     ///< one per test, in config order, at the fitted parameters
  std::vector<std::vector<EvalResult>> seed_runs;  ///< per test (calibration tests only): other seeds
  std::vector<EvalResult> noise_runs;     ///< the early seed replicates (noise probe)
  std::vector<EvalResult> size_runs;      ///< per calibration test at the size-check N (optional)
  Noise noise;
  std::vector<ParameterAssessment> parameters;
  std::vector<std::string> log;           ///< one line per stage decision
  int distinct_evaluations = 0;
  int preparation_only_evaluations = 0;
  bool budget_exhausted = false;
};

Result<CalibrationResult> run_calibration(const CalibrationConfig& config, Evaluator& evaluator);

}  // namespace grainfit::calibrate
