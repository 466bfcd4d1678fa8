// The F distribution against closed forms (no tables): F(2, d) and F(d, 2) have elementary CDFs,
// F(1, 1) is the square of a Cauchy variable, and F(m, d → ∞)·m is chi-square(m), whose 2-dof
// quantile is −2 ln(1 − p) and whose 1-dof quantile is the square of the normal's.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "grainfit/calibrate/f_distribution.hpp"
#include "grainfit/calibrate/identifiability.hpp"

namespace gc = grainfit::calibrate;

TEST(FDistribution, TwoNumeratorDofHasTheClosedFormQuantile) {
  // P(F <= f) = 1 − (1 + 2f/d)^(−d/2)  ⇒  f_p = (d/2)·((1 − p)^(−2/d) − 1).
  for (double d : {1.0, 2.0, 4.0, 7.0, 30.0}) {
    for (double p : {0.5, 0.9, 0.95, 0.99}) {
      const double exact = d / 2 * (std::pow(1 - p, -2 / d) - 1);
      EXPECT_NEAR(gc::f_quantile(p, 2, d), exact, 1e-8 * exact) << "d " << d << " p " << p;
    }
  }
}

TEST(FDistribution, TwoDenominatorDofHasTheClosedFormCdf) {
  // F(d1, 2): P(F <= f) = (d1 f / (d1 f + 2))^(d1/2).
  for (double d1 : {1.0, 3.0, 5.0}) {
    for (double f : {0.3, 1.0, 4.0, 19.0}) {
      const double exact = std::pow(d1 * f / (d1 * f + 2), d1 / 2);
      EXPECT_NEAR(gc::f_cdf(f, d1, 2), exact, 1e-12) << "d1 " << d1 << " f " << f;
    }
  }
}

TEST(FDistribution, OneOneIsASquaredCauchy) {
  // sqrt(F(1,1)) is |Cauchy|: the 95 % quantile is tan(0.475 π)².
  const double t = std::tan(0.475 * std::numbers::pi);
  EXPECT_NEAR(gc::f_quantile(0.95, 1, 1), t * t, 1e-7 * t * t);
}

TEST(FDistribution, ChiSquareHasTheClosedFormQuantiles) {
  EXPECT_NEAR(gc::chi2_quantile(0.95, 2), -2 * std::log(0.05), 1e-8);
  EXPECT_NEAR(gc::chi2_quantile(0.9, 4), 7.779440339734858, 1e-7);  // P = 1 − e^(−x/2)(1 + x/2) = 0.9, solved by hand
  // F(m, d)·m approaches chi-square(m): the gap falls like 1/d.
  const double c = gc::chi2_quantile(0.95, 3);
  EXPECT_LT(std::abs(3 * gc::f_quantile(0.95, 3, 1e4) - c), std::abs(3 * gc::f_quantile(0.95, 3, 1e2) - c) / 50);
}

TEST(FDistribution, AnExactNoiseUsesChiSquare) {
  EXPECT_NEAR(gc::slope_threshold(2, 0), -2 * std::log(0.05), 1e-6);     // chi-square(2), exact noise
  EXPECT_NEAR(gc::slope_threshold(1, 0), 1.959963984540054 * 1.959963984540054, 1e-5);  // z_0.975²
  EXPECT_NEAR(gc::t_threshold(0), 1.959963984540054, 1e-6);
}

TEST(FDistribution, FewNoiseDofRaiseTheThreshold) {
  // A noise pooled from 4 replicate dof: one slope needs chi2 above F(1,4) = t_0.975(4)², with
  // t_0.975(4)² = 7.7086... (its CDF for 2 dof numerator is checked above; here the ordering
  // that the change is for: the estimated noise asks for more than the exact one).
  EXPECT_GT(gc::slope_threshold(1, 4), 7.0);
  EXPECT_GT(gc::slope_threshold(1, 4), gc::slope_threshold(1, 20));
  EXPECT_GT(gc::slope_threshold(1, 20), gc::slope_threshold(1, 0));
  EXPECT_NEAR(gc::t_threshold(4) * gc::t_threshold(4), gc::slope_threshold(1, 4), 1e-9);
  // t with 2 dof has the closed-form quantile t = (2p'−1)·sqrt(2 / (1 − (2p'−1)²)), p' = 0.975.
  const double u = 2 * 0.975 - 1;
  EXPECT_NEAR(gc::t_threshold(2), u * std::sqrt(2 / (1 - u * u)), 1e-7);
}

TEST(FDistribution, BadArgumentsGiveNaN) {
  EXPECT_TRUE(std::isnan(gc::f_quantile(0, 1, 1)));
  EXPECT_TRUE(std::isnan(gc::f_quantile(1, 1, 1)));
  EXPECT_TRUE(std::isnan(gc::f_cdf(1, 0, 1)));
  EXPECT_TRUE(std::isnan(gc::incomplete_beta(1, 1, 1.5)));
  EXPECT_TRUE(std::isnan(gc::slope_threshold(0, 4)));
}

TEST(FDistribution, SatterthwaiteDofOfAnEstimatedNoisePlusAnExactAllowance) {
  EXPECT_EQ(gc::satterthwaite_dof(0.5, 4, 0.5), 4);  // no allowance: the seed noise's own dof
  // Equal parts: the variance doubles, the dof quadruple (4·2²).
  EXPECT_EQ(gc::satterthwaite_dof(1.0, 4, std::sqrt(2.0)), 16);
  // The allowance dominates (issue 11's loose twin: 0.58° seed noise, 1.69° allowance): the
  // total is nearly exact, and the t threshold falls from t(4) = 2.78 towards 1.96.
  const int dof = gc::satterthwaite_dof(0.58, 4, std::hypot(0.58, 1.688));
  EXPECT_GT(dof, 300);
  EXPECT_LT(gc::t_threshold(dof), 1.98);
  EXPECT_EQ(gc::satterthwaite_dof(std::nan(""), 4, 1.0), 0);
  EXPECT_EQ(gc::satterthwaite_dof(0.5, 0, 1.0), 0);
}
