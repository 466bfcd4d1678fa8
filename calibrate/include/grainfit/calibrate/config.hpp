#pragma once
// `sand.json` → typed, validated calibration settings (see README, "calibrate"). Every key is
// checked once here; curve files are loaded and checked too, so a bad input stops before any
// DEM run. Relative paths resolve against the config file's folder.
#include <optional>
#include <string>
#include <vector>

#include "grainfit/calibrate/curves.hpp"
#include "grainfit/material.hpp"
#include "grainfit/sample.hpp"
#include "grainfit/simulation.hpp"

namespace grainfit::calibrate {

struct Bounds {
  double lo = 0, hi = 0;
};

/// One laboratory test: one or more replicate curves under the same conditions.
struct LabTest {
  std::string name;               ///< for reports: the first file's stem (or test_id)
  std::vector<Curve> replicates;  ///< same kind and Pc (within 5 %)
  std::string kind;               ///< "drained" or "undrained"
  double Pc_kPa = 0;              ///< mean over replicates
  std::optional<double> n0;       ///< mean porosity after preparation, when the files give it
  // The mean curve on the common strain grid (NaN where a replicate has no data).
  std::vector<double> eps_a_pct, q_kPa, eps_v_pct, p_kPa;
  double eps_a_max_pct = 0;       ///< largest strain all replicates reach
};

/// The single density knob k ∈ [−1, 1] of §4.1 step 2: k > 0 adds adhesion during compaction
/// (σA = k·σA,max, looser), k < 0 lubricates (φc,comp from φc down to its lower bound, denser).
struct DensityKnob {
  double sigmaA_max_kPa = 0;    ///< min(fit bound, collapse_ratio·Pc): above it samples collapse (Fig. 7)
  double phi_c_comp_min_deg = 5;
};

struct Fidelity {
  std::size_t n_particles = 2000;
  double inertia_number = 1e-3;
  double dt_safety = 0.8;
  int uncertainty_seeds = 2;  ///< extra sample seeds for the final parameters
  /// 1/s; > 0 compacts (and re-equilibrates after the release) at this fixed largest strain
  /// rate, whatever Pc, instead of the default two-rate protocol (I = 1e-2, then 1e-3 once
  /// p > Pc/2). The density a given σA or φc,comp reaches depends on it: the YADE twin
  /// (data/table2-twin) compacted at 0.1 /s, and only at that rate does σA = Pc collapse at
  /// the release as it does there (experiments/vs_yade/README.md).
  double compaction_strain_rate_per_s = 0;
};

struct OptimiserSettings {
  int max_evaluations = 30;
  double phi0_tolerance_deg = 0.5;   ///< stage 1 stops when |φ0 − target| is below it
  double knob_tolerance = 0.05;      ///< stage 2-3 iteration stops when k moves less
  double phi_c_tolerance_deg = 1.0;  ///< and φc moves less
  int iterations = 2;                ///< passes over stages 2-3
  int parallel = 2;                  ///< DEM evaluations at once (threads, one core each)
};

struct CalibrationConfig {
  std::string file;  ///< the config's path
  SampleOptions sample;
  ContactModel fixed;  ///< Ec, αs, αr (and the rest of the law); ηr, φc come from the fit
  Bounds eta_r{0.0, 1.0};
  Bounds phi_c_deg{15, 40};
  Bounds sigmaA_kPa{0, 400};
  Bounds phi_c_comp_deg{5, 30};
  double collapse_ratio = 1.25;  ///< σA/Pc above which the knob does not go
  LabTest calibration;
  std::vector<LabTest> validations;
  double residual_from_pct = 25;     ///< φ0 window start (the paper: 25 %)
  Bounds strain_range_pct{0, 30};    ///< where curve residuals are computed
  Fidelity fidelity;
  OptimiserSettings optimiser;
  std::string output_dir;
  /// Published values to print beside the fit (e.g. the paper's Table 2), with their source.
  std::vector<std::pair<std::string, double>> reference;
  std::string reference_source;
  std::string source_text;           ///< the config as read, stored in the report
  DensityKnob knob() const;
};

/// Quick preset: the whole pipeline in well under two minutes (small N, fast loading).
void apply_quick_preset(CalibrationConfig& c);

Result<CalibrationConfig> load_calibration_config(const std::string& path);

}  // namespace grainfit::calibrate
