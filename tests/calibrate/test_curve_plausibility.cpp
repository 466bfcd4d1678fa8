// check_plausible: the unit and sign mistakes that every reader accepts as numbers. Each rule is
// tried on both sides of its threshold, on a curve shaped like a real drained test (q rising to
// a peak of about 2.5 Pc, contraction then dilation).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "grainfit/calibrate/curves.hpp"

namespace grainfit::calibrate {
namespace {

Curve drained_test(double eps_a_max_pct = 20, double q_peak_over_pc = 2.5) {
  Curve c;
  c.file = "t.csv";
  c.kind = "drained";
  c.Pc_kPa = 100;
  for (int k = 0; k <= 40; ++k) {
    const double e = eps_a_max_pct * k / 40.0;
    c.eps_a_pct.push_back(e);
    c.q_kPa.push_back(q_peak_over_pc * c.Pc_kPa * (1 - std::exp(-e / 1.5)));
    c.eps_v_pct.push_back(1.0 * e / (1 + e) - 0.1 * e);  // contraction to about 0.8 %, then dilation
  }
  return c;
}

bool rejected(Curve c, const std::string& words) {
  const Status st = check_plausible(c);
  return !st && st.message().find(words) != std::string::npos;
}

TEST(CurvePlausibility, RealisticDrainedTestPassesWithoutWarnings) {
  Curve c = drained_test();
  EXPECT_TRUE(check_plausible(c));
  EXPECT_TRUE(c.warnings.empty());
}

TEST(CurvePlausibility, NegativeAxialStrain) {
  Curve c = drained_test();
  c.eps_a_pct[0] = -0.04;  // a transducer zeroed 0.04 % off: within the scatter, accepted
  EXPECT_TRUE(check_plausible(c));
  c.eps_a_pct[0] = -0.06;
  EXPECT_TRUE(rejected(c, "axial strain -0.06 % at point 1 is negative"));
  Curve flipped = drained_test();
  for (double& e : flipped.eps_a_pct) e = -e - 0.01;
  EXPECT_TRUE(rejected(flipped, "every axial strain is <= 0"));
}

TEST(CurvePlausibility, AxialStrainAsFraction) {
  EXPECT_TRUE(rejected(drained_test(0.2), "column eps_a_pct reaches only 0.2 %"));
  Curve to_one = drained_test(1.0);  // a test to 1 % is short but possible
  EXPECT_TRUE(check_plausible(to_one));
}

TEST(CurvePlausibility, VolumetricStrainAsFraction) {
  Curve c = drained_test();
  for (double& v : c.eps_v_pct) v /= 100;
  EXPECT_TRUE(rejected(c, "column eps_v_pct: the volumetric strain never exceeds"));
  // The same small volume change up to only 4 % of axial strain is not judged (too short a test
  // to know).
  Curve short_test = drained_test(4);
  for (double& v : short_test.eps_v_pct) v /= 100;
  EXPECT_TRUE(check_plausible(short_test));
  // An undrained curve has no eps_v to judge.
  Curve u = drained_test();
  u.kind = "undrained";
  u.eps_v_pct.clear();
  EXPECT_TRUE(check_plausible(u));
}

TEST(CurvePlausibility, DeviatorStress) {
  Curve zero = drained_test();
  for (double& q : zero.q_kPa) q = 0;
  EXPECT_TRUE(rejected(zero, "column q_kPa is never positive"));
  Curve flat = drained_test(20, 0.009);  // q up to 0.9 kPa at Pc 100 kPa: MPa read as kPa
  EXPECT_TRUE(rejected(flat, "column q_kPa hardly changes"));
  Curve pa = drained_test(20, 2500);  // kPa written in Pa
  EXPECT_TRUE(rejected(pa, "above 60 deg"));
  // q/σ3 = 2 sinφ/(1 − sinφ): 12.9 at 60°, 0.42 at 10°.
  Curve steep = drained_test(20, 12.5);
  EXPECT_TRUE(check_plausible(steep));
  Curve low = drained_test(20, 0.3);
  EXPECT_TRUE(check_plausible(low));
  ASSERT_EQ(low.warnings.size(), 1u);
  EXPECT_NE(low.warnings[0].find("below 10 deg"), std::string::npos);
  Curve ok = drained_test(20, 0.5);
  EXPECT_TRUE(check_plausible(ok));
  EXPECT_TRUE(ok.warnings.empty());
}

}  // namespace
}  // namespace grainfit::calibrate
