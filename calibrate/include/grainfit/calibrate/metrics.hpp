#pragma once
// How far a simulated test is from its laboratory counterpart: friction angles (peak and
// residual), curve RMS over the configured strain range, porosity after preparation.
#include "grainfit/calibrate/config.hpp"
#include "grainfit/calibrate/evaluator.hpp"

namespace grainfit::calibrate {

struct LabMetrics {
  double phi_peak_deg = 0, phi_residual_deg = 0, q_peak_kPa = 0, eps_v_range_pct = 0;
};

/// φp and φ0 of a laboratory curve (σ3 = Pc on a drained path, σ1 = σ3 + q; on an undrained
/// one σ3 = p − q/3), φ0 from the mean stresses over eps_a ≥ residual_from_pct.
LabMetrics lab_metrics(const LabTest& test, double residual_from_pct);

struct Residuals {
  double phi_peak_error_deg = 0;      ///< simulated − experimental (NaN for undrained tests)
  double phi_residual_error_deg = 0;
  double rms_q_rel = 0;               ///< RMS(q_sim − q_exp) / q_peak,exp over the strain range
  double rms_eps_v_pct = 0;           ///< RMS(εv,sim − εv,exp), % (drained)
  double rms_p_rel = 0;               ///< RMS(p_sim − p_exp) / Pc (undrained)
  double n0_sim = 0;
  double n0_exp = std::nan("");
  /// Dimensionless misfit of stages 2-3: rms_q_rel + rms_eps_v / (εv range of the experiment)
  /// (drained), rms_q_rel + rms_p_rel (undrained).
  double objective = 0;
};

Residuals residuals(const EvalResult& sim, const LabTest& test, const CalibrationConfig& config);

}  // namespace grainfit::calibrate
