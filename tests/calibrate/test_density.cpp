// Reachable densities: the knob stops where n0(σA) peaks (a collapse beyond it is not inverted
// into), a density target is inverted on the rising branch, and a target outside the reachable
// range is reported with the numbers and the setting that would reach it.
#include <gtest/gtest.h>

#include "grainfit/calibrate/density.hpp"

namespace grainfit::calibrate {
namespace {

// A scan like the one measured on the Table 2 material at 200 kPa: lubrication makes denser
// samples, adhesion looser ones up to σA = 300 kPa, beyond which the sample collapses.
ReachableDensity collapsing_scan() {
  ReachableDensity r;
  r.Pc_kPa = 200;
  r.phi_c_deg = 30;
  r.points = {{0, 5, 0.390, true},   {0, 17.5, 0.420, true}, {0, 30, 0.450, true},  {100, 30, 0.465, true},
              {200, 30, 0.480, true}, {300, 30, 0.490, true}, {400, 30, 0.455, true}};
  r.n_min = 0.390;
  r.n_max = 0.490;
  r.sigmaA_at_n_max_kPa = 300;
  r.collapse = true;
  r.n_at_largest_sigmaA = 0.455;
  return r;
}

TEST(Density, SummaryFindsThePeakAndTheCollapse) {
  const ReachableDensity r = collapsing_scan();
  std::vector<EvalRequest> scan;
  std::vector<EvalResult> res;
  LabTest t;
  t.Pc_kPa = 200;
  DensityKnob k{400, 5};
  for (const ReachablePoint& p : r.points) {
    EvalRequest q;
    q.test = &t;
    q.knob = k;
    q.params = {0.2, p.sigmaA_kPa > 0 ? p.sigmaA_kPa / 400 : -(30 - p.phi_c_comp_deg) / 25, 30};
    scan.push_back(q);
    EvalResult e;
    e.ok = true;
    e.n0 = p.n0;
    res.push_back(e);
  }
  const ReachableDensity s = summarise_scan(scan, res, 30);
  EXPECT_DOUBLE_EQ(s.n_min, 0.390);
  EXPECT_DOUBLE_EQ(s.n_max, 0.490);
  EXPECT_NEAR(s.sigmaA_at_n_max_kPa, 300, 1e-9);
  EXPECT_TRUE(s.collapse);
  EXPECT_DOUBLE_EQ(s.n_at_largest_sigmaA, 0.455);
}

TEST(Density, KnobStopsAtThePeakAndInvertsTheRisingBranch) {
  const ReachableDensity r = collapsing_scan();
  DensityGroup g;
  CalibrationConfig c;
  c.phi_c_comp_deg = {5, 30};
  const DensityKnob k = knob_for_group(c, g, r);
  EXPECT_DOUBLE_EQ(k.sigmaA_max_kPa, 300);
  EXPECT_EQ(k.lo, -1);
  EXPECT_EQ(k.hi, 1);
  // 0.455 is both σA = 400 kPa (collapsed) and σA = 33 kPa: the rising branch gives the latter.
  EXPECT_NEAR(knob_for_n0(k, r, 0.455), (100.0 / 3) / 300, 1e-9);
  EXPECT_NEAR(knob_for_n0(k, r, 0.405), -0.75, 1e-9);  // halfway between φc,comp 5° and 17.5°
  EXPECT_DOUBLE_EQ(knob_for_n0(k, r, 0.60), 1.0);      // clamped to the loosest
  EXPECT_DOUBLE_EQ(knob_for_n0(k, r, 0.30), -1.0);     // and to the densest
}

TEST(Density, PreparationKindLimitsTheKnob) {
  const ReachableDensity r = collapsing_scan();
  CalibrationConfig c;
  DensityGroup g;
  g.preparation = PreparationKind::kLubrication;
  EXPECT_EQ(knob_for_group(c, g, r).hi, 0);
  g.preparation = PreparationKind::kAdhesion;
  EXPECT_EQ(knob_for_group(c, g, r).lo, 0);
  g.preparation = PreparationKind::kNone;
  EXPECT_EQ(knob_for_group(c, g, r).lo, knob_for_group(c, g, r).hi);
}

TEST(Density, RelativeDensityMapsOntoTheReachableVoidRatios) {
  const ReachableDensity r = collapsing_scan();
  CalibrationConfig c;
  c.density_measure = DensityMeasure::kRelativeDensity;
  DensityGroup g;
  g.Dr_pct = 25;
  const double e_max = 0.49 / 0.51, e_min = 0.39 / 0.61, e = e_max - 0.25 * (e_max - e_min);
  EXPECT_NEAR(density_target_n0(c, g, r), e / (1 + e), 1e-12);
  EXPECT_NEAR(model_relative_density_pct(r, e / (1 + e)), 25, 1e-9);
}

TEST(Density, UnreachableTargetsNameTheRangeAndTheSetting) {
  const ReachableDensity r = collapsing_scan();
  CalibrationConfig c;
  DensityGroup g;
  g.name = "very_loose";
  const std::string loose = reachability_problem(c, g, r, 0.52);
  EXPECT_NE(loose.find("target n0 0.5200 is looser than"), std::string::npos) << loose;
  EXPECT_NE(loose.find("n0 0.3900 to 0.4900 at Pc = 200 kPa"), std::string::npos) << loose;
  EXPECT_NE(loose.find("compaction_strain_rate_per_s"), std::string::npos) << loose;
  EXPECT_NE(loose.find("beyond 300 kPa collapses"), std::string::npos) << loose;
  const std::string dense = reachability_problem(c, g, r, 0.35);
  EXPECT_NE(dense.find("denser than"), std::string::npos) << dense;
  EXPECT_NE(dense.find("phi_c_comp_deg"), std::string::npos) << dense;
  EXPECT_EQ(reachability_problem(c, g, r, 0.45), "");
  EXPECT_EQ(reachability_problem(c, g, r, 0.491), "");  // within the n0 scatter of the edge
}

}  // namespace
}  // namespace grainfit::calibrate
