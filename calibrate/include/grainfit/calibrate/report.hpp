#pragma once
// Calibration outputs: report.json (fitted parameters, uncertainties, every DEM evaluation
// with its parameters, metrics, wall time and stage, residuals per test), report.h5 (all
// simulated curves), PNG figures of experiment against the calibrated model, and the summary
// table printed at the end.
#include <string>

#include "grainfit/calibrate/stages.hpp"

namespace grainfit::calibrate {

struct RunInfo {
  double wall_time_s = 0;
  int new_evaluations = 0, cached_evaluations = 0;
  int reused_preparations = 0;  ///< new runs that started from a sample prepared earlier in this process
  bool quick = false;
};

Status write_report(const CalibrationConfig& config, const CalibrationResult& result, const Evaluator& evaluator,
                    const RunInfo& info);

/// The summary table (parameter | fitted ± uncertainty | reference; residuals per test).
std::string summary_text(const CalibrationConfig& config, const CalibrationResult& result, const RunInfo& info);

}  // namespace grainfit::calibrate
