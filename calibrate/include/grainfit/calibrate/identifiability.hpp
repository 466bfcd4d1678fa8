#pragma once
// Whether the tests given determine each fitted parameter, and how well.
//
// An interval here is ±1 standard deviation of the parameter from the seed noise of one DEM
// run (sample seeds replicated at the fitted point, pooled over tests) carried through the local
// sensitivity of the metric that sets the parameter: σ(φ0)/|dφ0/dηr| for ηr, σ(φp)/sqrt(Σ b²)
// for φc (b: each test's dφp/dφc), sqrt(σ(misfit)/curvature) for a group's knob. A parameter is
// "determined" when its sensitivity stands clear of the noise (a test below); otherwise the
// value the runs used is reported as not determined, with the kind of test that would
// determine it.
#include <cmath>
#include <string>
#include <vector>

namespace grainfit::calibrate {

/// Seed scatter of one run (standard deviations), pooled over the replicate sets of several tests.
struct Noise {
  double phi_residual_deg = std::nan(""), phi_peak_deg = std::nan(""), objective = std::nan(""), n0 = std::nan("");
  int dof = 0;  ///< degrees of freedom of the pooled estimate
};

/// Pooled standard deviation of several replicate sets (each set: one test at one point).
double pooled_sd(const std::vector<std::vector<double>>& sets, int* dof = nullptr);

/// Stage 3's linear model of each drained calibration test's peak error against φc:
/// e_i(φc) = a_i + b_i·(φc − centre), fitted by least squares over the stage's points.
struct PeakLine {
  std::size_t test = 0;
  double a = 0, b = 0;  ///< degrees; degrees of φp per degree of φc
  double sxx = 0;       ///< Σ (φc − mean)² of its points: the slope's variance is σ²/sxx
  int points = 0;
};
struct PeakModel {
  double centre = 30;
  std::vector<PeakLine> lines;
  /// φc that minimises Σ e_i² (NaN when every slope is zero).
  double best_phi_c() const;
  /// Σ b_i² sxx_i / σ²: chi-square of "φc changes no peak", about the number of lines if so.
  double chi2(double sigma_phi_peak_deg) const;
  /// sqrt(Σ b_i²): combined sensitivity of the peaks to φc.
  double sensitivity() const;
};
PeakModel fit_peak_model(const std::vector<std::size_t>& tests, const std::vector<std::vector<double>>& phi_c,
                         const std::vector<std::vector<double>>& error, double centre);

/// The level of every "determined" test here: 95 %, about 2 sigma.
inline constexpr double kDeterminedLevel = 0.95;

/// The threshold of chi2 (as PeakModel::chi2 computes it, with the pooled seed noise) above
/// which "the m slopes are all zero" is rejected at kDeterminedLevel: m·F(m, noise_dof), since
/// the noise is estimated from noise_dof replicate degrees of freedom (an F test; with
/// noise_dof <= 0, a noise taken as exact, chi-square(m)).
double slope_threshold(int lines, int noise_dof);

/// Welch–Satterthwaite's effective degrees of freedom of a noise total_sd² = seed_sd² + c², where
/// seed_sd is estimated from seed_dof degrees of freedom and c is a stated (exact) allowance:
/// seed_dof·(total_sd² / seed_sd²)², capped at 1e6; 0 ("exact") when the seed noise is unknown.
int satterthwaite_dof(double seed_sd, int seed_dof, double total_sd);

/// The same for one slope against its standard error: |b| / se above sqrt(F(1, noise_dof)),
/// Student's t at the two-sided kDeterminedLevel (2.78 at 4 dof, 1.96 for an exact noise).
double t_threshold(int noise_dof);

struct ParameterAssessment {
  std::string name;              ///< "eta_r", "phi_c_deg", "knob[loose]"
  double value = std::nan("");   ///< the value the runs used
  /// ±1 sd (see above) whenever a sensitivity is known; meaningful as an interval only when
  /// `determined` (the summary prints it only then; report.json always, beside the flag).
  double sigma = std::nan("");
  double lo = 0, hi = 0;         ///< allowed range
  double sensitivity = std::nan("");
  std::string sensitivity_unit;  ///< e.g. "deg of phi_0 per unit eta_r"
  double noise = std::nan("");   ///< the metric's seed noise
  std::string noise_unit;
  bool determined = false;
  std::vector<std::string> flags;  ///< at a bound, at the edge of a search bracket, ...
  std::string note;                ///< plain words, e.g. "not determined by these tests; add a dense test"
};

/// Flags a value at a bound (within 1 % of the range) or at the edge of its last search bracket.
void flag_edges(ParameterAssessment& a, double bracket_lo, double bracket_hi);

}  // namespace grainfit::calibrate
