#pragma once
// The staged calibration of §4.1: (1) ηr from the residual friction angle φ0 (φc at 30°, no
// adhesion or lubrication); (2) the density knob for the volumetric response and the peak;
// (3) φc to refine them; stages 2-3 repeated until the changes fall below tolerances. Each
// stage fits a surrogate through its DEM points (see surrogate.hpp) and moves to its optimum.
#include <string>
#include <vector>

#include "grainfit/calibrate/evaluator.hpp"
#include "grainfit/calibrate/metrics.hpp"
#include "grainfit/calibrate/surrogate.hpp"

namespace grainfit::calibrate {

struct ParameterUncertainty {
  double eta_r = std::nan(""), knob = std::nan(""), phi_c_deg = std::nan("");
  /// Spread (standard deviation) over sample seeds at the fitted parameters.
  double phi_residual_deg = 0, phi_peak_deg = 0, n0 = 0, objective = 0;
  int seeds = 1;
};

struct CalibrationResult {
  Params fitted;
  PreparationSettings preparation;  ///< the knob in σA / φc,comp terms
  ParameterUncertainty uncertainty;
  EvalResult calibration;                 ///< the fitted parameters on the calibration test
  std::vector<EvalResult> seed_runs;      ///< the same with other sample seeds
  std::vector<EvalResult> validation_runs;
  double target_phi_residual_deg = 0;
  Quadratic phi0_of_eta;                  ///< stage 1 surrogate
  std::vector<std::string> log;           ///< one line per stage decision
  int distinct_evaluations = 0;
  bool budget_exhausted = false;
};

Result<CalibrationResult> run_calibration(const CalibrationConfig& config, Evaluator& evaluator);

}  // namespace grainfit::calibrate
