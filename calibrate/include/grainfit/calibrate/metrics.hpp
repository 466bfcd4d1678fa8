#pragma once
// How far a simulated test is from its laboratory counterpart: friction angles (peak and
// residual), curve RMS over the configured strain range, porosity after preparation. Every
// comparison is made in the test file's strain measure: the simulation (logarithmic strains) is
// converted first, so that windows and residuals compare the same states.
#include "grainfit/calibrate/config.hpp"
#include "grainfit/calibrate/evaluator.hpp"

namespace grainfit::calibrate {

struct LabMetrics {
  double phi_peak_deg = 0, phi_residual_deg = 0, q_peak_kPa = 0, eps_v_range_pct = 0;
  /// The residual window [residual_from_pct, end]: how much the mobilised friction angle moves
  /// across it (slope of a least-squares line × window length, degrees) and its dilatancy
  /// |dεv/dεa| (the same line's slope, dimensionless). A window is steady when both are small:
  /// only then is its φ0 a critical-state angle that sets ηr (§4.1 step 1).
  double window_phi_change_deg = std::nan("");
  double window_dilatancy = std::nan("");
  int window_points = 0;
  bool steady = false;
};

/// φp and φ0 of a laboratory curve. σ3 is the measured radial stress when the file gives it,
/// else Pc on a drained path; on an undrained one σ3 = p − q/3. σ1 = σ3 + q; φ0 from the mean
/// stresses over εa ≥ residual_from_pct (in the file's measure).
LabMetrics lab_metrics(const LabTest& test, const CalibrationConfig& config);

/// A simulated curve with its strains in the test's measure.
struct SimCurve {
  std::vector<double> eps_a_pct, q_kPa, eps_v_pct, p_kPa;
};
SimCurve in_test_measure(const EvalResult& sim, const LabTest& test);

/// φp and φ0 of a simulation, on the test's strain measure and window (σ3 = p − q/3).
struct SimMetrics {
  double phi_peak_deg = std::nan(""), phi_residual_deg = std::nan("");
};
SimMetrics sim_metrics(const EvalResult& sim, const LabTest& test, const CalibrationConfig& config);

struct Residuals {
  double phi_peak_error_deg = 0;      ///< simulated − experimental (NaN for undrained tests)
  double phi_residual_error_deg = 0;
  double rms_q_rel = 0;               ///< RMS(q_sim − q_exp) / q_peak,exp over the strain range
  double rms_eps_v_pct = 0;           ///< RMS(εv,sim − εv,exp), % (drained)
  double rms_p_rel = 0;               ///< RMS(p_sim − p_exp) / Pc (undrained)
  double n0_sim = 0;
  double n0_exp = std::nan("");
  /// Dimensionless misfit of a test: rms_q_rel + rms_eps_v / max(0.5 %, εv range of the
  /// experiment) (drained), rms_q_rel + rms_p_rel (undrained). Each term is about 0.1 for a
  /// fair fit, so stress and volume weigh alike.
  double objective = 0;
};

Residuals residuals(const EvalResult& sim, const LabTest& test, const CalibrationConfig& config);

}  // namespace grainfit::calibrate
