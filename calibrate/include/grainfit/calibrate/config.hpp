#pragma once
// `sand.json` → typed, validated calibration settings (see README, "calibrate"). Every key is
// checked once here; curve files are loaded and checked too, so a bad input stops before any
// DEM run. Relative paths resolve against the config file's folder.
//
// A calibration is of a sand: its tests (any number, each with replicates allowed) belong to
// density groups. The contact parameters (ηr, φc) are shared by every test; each group has one
// preparation parameter (the density knob below) shared by its tests at every pressure, as
// Table 2's σA = 200 kPa is. A test's role says whether it is fitted or only predicted.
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

enum class TestRole { kCalibration, kValidation };

/// One laboratory test: one or more replicate curves under the same conditions.
struct LabTest {
  std::string name;               ///< for reports: test_id, else the first file's stem
  std::vector<Curve> replicates;  ///< same kind, Pc (within 5 %) and strain measure
  std::string kind;               ///< "drained" or "undrained"
  double Pc_kPa = 0;              ///< mean over replicates
  std::optional<double> n0;       ///< mean porosity after preparation, when the files give it
  std::optional<double> e0;       ///< mean void ratio before shearing, when given
  /// Relative density before shearing, %, from the database (Dr_0, or from e0 with its e_max and
  /// e_min); the density measure that transfers from a real sand to spheres.
  std::optional<double> Dr_pct;
  StrainMeasure strain_measure = StrainMeasure::kEngineering;  ///< of every curve of this test
  std::size_t group = 0;          ///< index into CalibrationConfig::groups
  TestRole role = TestRole::kCalibration;
  // The mean curve on the common 0.1 % strain grid (NaN where a replicate has no data), strains
  // in the file's measure. sigma3_kPa is empty unless every replicate gives the measured σ3.
  std::vector<double> eps_a_pct, q_kPa, eps_v_pct, p_kPa, sigma3_kPa;
  double eps_a_max_pct = 0;       ///< largest strain all replicates reach, in the file's measure
  bool calibration() const { return role == TestRole::kCalibration; }
  bool drained() const { return kind == "drained"; }
};

/// How a group's density is set during compaction (§3.3): adhesion σA (looser), lubrication
/// φc,comp < φc (denser), either (auto: the fit or the density target chooses), or neither.
enum class PreparationKind { kAuto, kAdhesion, kLubrication, kNone };

/// What "the density of a group" means when a group is prepared to a density instead of fitted.
enum class DensityMeasure {
  kPorosity,         ///< n0 itself: the curves come from the same kind of model (the YADE twins)
  kRelativeDensity,  ///< the laboratory Dr mapped onto the model's loosest and densest reachable n0
};

/// The density knob k ∈ [−1, 1] of one group (§4.1 step 2): k > 0 adds adhesion during
/// compaction (σA = k·σA,max, looser), k < 0 lubricates (φc,comp from φc down to its lower bound,
/// denser), k = 0 is plain compaction at φc.
struct DensityKnob {
  double sigmaA_max_kPa = 0;     ///< the σA where n0(σA) peaks: beyond it samples collapse (Fig. 7)
  double phi_c_comp_min_deg = 5;
  double lo = -1, hi = 1;        ///< the part of [−1, 1] the group's preparation kind allows
};

struct DensityGroup {
  std::string name;
  PreparationKind preparation = PreparationKind::kAuto;
  std::vector<std::size_t> tests;  ///< indices into CalibrationConfig::tests
  double reference_Pc_kPa = 0;     ///< where its density is measured: its first calibration test's Pc
  std::optional<double> n0;        ///< mean n0 of its tests, when every test gives it
  std::optional<double> Dr_pct;    ///< mean Dr of its tests, when every test gives it
  bool has_calibration_tests = false;
};

struct Fidelity {
  std::size_t n_particles = 2000;
  /// Of the shear. 1e-2: in experiments/results/fidelity (Table 2, 200 kPa, N = 2,000) it moved
  /// φ0 by −0.24 ± 0.16° (48 seeds, loose) and φp by −0.01 ± 0.28° (16, dense) from I = 1e-3,
  /// neither resolved, with the same seed scatter, at a quarter of the CPU time.
  double inertia_number = 1e-2;
  double dt_safety = 0.8;
  int uncertainty_seeds = 2;  ///< extra sample seeds for the final parameters
  /// Samples per point: every evaluation the stages ask for is the mean of this many runs at
  /// derived seeds (seed_mean.hpp), so each point carries 1/sqrt(m) of one run's scatter. A
  /// setting of the calibration, never a function of the MPI ranks: the same settings give the
  /// same answer on any number of ranks.
  int seeds_per_point = 1;
  /// 1/s; > 0 compacts (and re-equilibrates after the release) at this fixed largest strain
  /// rate, whatever Pc, instead of the default two-rate protocol (I = 1e-2, then 1e-3 once
  /// p > Pc/2). The density a given σA or φc,comp reaches depends on it: the YADE twin
  /// (data/table2-twin) compacted at 0.1 /s, and only at that rate does σA = Pc collapse at
  /// the release as it does there (experiments/vs_yade/README.md).
  double compaction_strain_rate_per_s = 0;
  /// > 0: after the fit, rerun the fitted parameters on the calibration tests with this many
  /// spheres (e.g. 10,000, the paper's size) and report the size bias of φp and φ0.
  std::size_t size_check_n_particles = 0;
};

struct OptimiserSettings {
  /// Shear runs allowed (preparation-only runs are not counted); 0: 24 per calibration test plus
  /// the final runs.
  int max_evaluations = 0;
  double phi0_tolerance_deg = 0.5;   ///< stage 1 stops when |φ0 − target| is below it
  double knob_tolerance = 0.05;      ///< stage 2-3 iteration stops when every k moves less
  double phi_c_tolerance_deg = 1.0;  ///< and φc moves less
  int iterations = 2;                ///< passes over stages 2-3
  int parallel = 2;                  ///< DEM evaluations at once (threads, one core each)
  /// A residual window counts as steady (its φ0 may set ηr) when φ moves less than this across
  /// it and |dεv/dεa| stays below steady_dilatancy.
  double steady_phi_change_deg = 1.0;
  double steady_dilatancy = 0.05;
};

struct CalibrationConfig {
  std::string file;  ///< the config's path
  SampleOptions sample;
  ContactModel fixed;  ///< Ec, αs, αr (and the rest of the law); ηr, φc come from the fit
  Bounds eta_r{0.0, 1.0};
  Bounds phi_c_deg{15, 40};
  Bounds sigmaA_kPa{0, 400};
  Bounds phi_c_comp_deg{5, 30};
  /// σA/Pc up to which the reachable-density scan looks for the collapse (n0's maximum).
  double collapse_scan_max_ratio = 2.0;
  std::vector<LabTest> tests;
  std::vector<DensityGroup> groups;
  DensityMeasure density_measure = DensityMeasure::kPorosity;
  double residual_from_pct = 25;     ///< φ0 window start (the paper: 25 %), in each file's measure
  Bounds strain_range_pct{0, 30};    ///< where curve residuals are computed
  Fidelity fidelity;
  OptimiserSettings optimiser;
  std::string output_dir;
  /// Published values to print beside the fit (e.g. the paper's Table 2), with their source.
  std::vector<std::pair<std::string, double>> reference;
  std::string reference_source;
  std::string source_text;           ///< the config as read, stored in the report

  std::vector<std::size_t> calibration_tests() const;
  std::vector<std::size_t> validation_tests() const;
};

/// Quick preset: the whole pipeline in a few minutes at most (small N, fast loading).
void apply_quick_preset(CalibrationConfig& c);

Result<CalibrationConfig> load_calibration_config(const std::string& path);

const char* preparation_name(PreparationKind k);
const char* density_measure_name(DensityMeasure m);

}  // namespace grainfit::calibrate
