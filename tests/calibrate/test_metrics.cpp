// Residuals compare like with like: a simulation (logarithmic strains) is converted to the test
// file's measure before any window or residual, and the measured σ3 of a file sets its friction
// angles when it has one.
#include <gtest/gtest.h>

#include <cmath>

#include "grainfit/calibrate/metrics.hpp"
#include "grainfit/calibrate/strain_measure.hpp"
#include "grainfit/measure.hpp"

namespace grainfit::calibrate {
namespace {

// A drained simulation in log strain: q rises and saturates, εv contracts then dilates.
EvalResult simulated() {
  EvalResult r;
  r.ok = true;
  for (int k = 0; k <= 300; ++k) {
    const double e = 0.1 * k;  // % log
    const double q = 300 * (1 - std::exp(-e / 2)), ev = 2 * std::sin(e / 6);
    r.eps_a_pct.push_back(e);
    r.q_kPa.push_back(q);
    r.eps_v_pct.push_back(ev);
    r.p_kPa.push_back(200 + q / 3);
  }
  return r;
}

// The same states written in measure m, resampled on a 0.1 % grid of that measure.
LabTest as_test(const EvalResult& sim, StrainMeasure m) {
  LabTest t;
  t.kind = "drained";
  t.Pc_kPa = 200;
  t.strain_measure = m;
  std::vector<double> x;
  for (double e : sim.eps_a_pct) x.push_back(to_measure_pct(e, m));
  std::vector<double> ev;
  for (double e : sim.eps_v_pct) ev.push_back(to_measure_pct(e, m));
  for (double e = 0; e <= x.back(); e += 0.1) t.eps_a_pct.push_back(e);
  t.q_kPa = resample(x, sim.q_kPa, t.eps_a_pct);
  t.eps_v_pct = resample(x, ev, t.eps_a_pct);
  t.eps_a_max_pct = t.eps_a_pct.back();
  return t;
}

CalibrationConfig config() {
  CalibrationConfig c;
  c.residual_from_pct = 15;
  c.strain_range_pct = {0, 30};
  return c;
}

TEST(Metrics, SimulationIsComparedInTheFilesMeasure) {
  const EvalResult sim = simulated();
  const CalibrationConfig c = config();
  for (StrainMeasure m : {StrainMeasure::kLog, StrainMeasure::kEngineering}) {
    const Residuals r = residuals(sim, as_test(sim, m), c);
    EXPECT_LT(r.rms_q_rel, 2e-4) << measure_name(m);  // interpolation only
    EXPECT_LT(r.rms_eps_v_pct, 2e-4) << measure_name(m);
    EXPECT_LT(std::abs(r.phi_residual_error_deg), 0.02) << measure_name(m);
  }
  // Engineering values labelled as log: the comparison is then between different states, and
  // the residuals show it (at 20 % the two measures differ by 2.3 %).
  LabTest wrong = as_test(sim, StrainMeasure::kEngineering);
  wrong.strain_measure = StrainMeasure::kLog;
  const Residuals bad = residuals(sim, wrong, c);
  EXPECT_GT(bad.rms_eps_v_pct, 0.05);
}

TEST(Metrics, MeasuredSigma3SetsTheFrictionAngles) {
  LabTest t;
  t.kind = "drained";
  t.Pc_kPa = 100;
  for (int k = 0; k <= 200; ++k) {
    t.eps_a_pct.push_back(0.1 * k);
    t.q_kPa.push_back(100);
    t.eps_v_pct.push_back(0);
  }
  const CalibrationConfig c = config();
  // σ3 = Pc: sin φ = 100 / 300.
  EXPECT_NEAR(lab_metrics(t, c).phi_peak_deg, std::asin(1.0 / 3) * 180 / M_PI, 1e-9);
  // A measured σ3 of 50 kPa: sin φ = 100 / 200.
  t.sigma3_kPa.assign(t.eps_a_pct.size(), 50);
  EXPECT_NEAR(lab_metrics(t, c).phi_peak_deg, 30, 1e-9);
  EXPECT_NEAR(lab_metrics(t, c).phi_residual_deg, 30, 1e-9);
}

TEST(Metrics, SteadyWindowIsJudgedFromSlopes) {
  LabTest t;
  t.kind = "drained";
  t.Pc_kPa = 100;
  for (int k = 0; k <= 300; ++k) {
    t.eps_a_pct.push_back(0.1 * k);
    t.q_kPa.push_back(150);
    t.eps_v_pct.push_back(-0.2 * 0.1 * k);  // still dilating: dεv/dεa = -0.2
  }
  CalibrationConfig c = config();
  c.residual_from_pct = 25;
  LabMetrics m = lab_metrics(t, c);
  EXPECT_NEAR(m.window_dilatancy, 0.2, 1e-9);
  EXPECT_FALSE(m.steady);
  for (double& e : t.eps_v_pct) e = 1.0;  // at constant volume
  m = lab_metrics(t, c);
  EXPECT_NEAR(m.window_phi_change_deg, 0, 1e-9);
  EXPECT_TRUE(m.steady);
  for (std::size_t k = 0; k < t.q_kPa.size(); ++k) t.q_kPa[k] = 100 + 4 * t.eps_a_pct[k];  // q still rising
  EXPECT_FALSE(lab_metrics(t, c).steady);
}

}  // namespace
}  // namespace grainfit::calibrate
