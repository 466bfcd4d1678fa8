#pragma once
// Fisher's F distribution, for significance tests whose noise is itself estimated from a few
// replicates. A slope tested against a seed noise pooled over d replicate degrees of freedom
// follows F(m, d), not chi-square(m)/m: with d = 4, "2 sigma" (95 %) needs F > 7.71 for one
// slope, not 3.84. Treating a noise from 2 to 6 degrees of freedom as exact called parameters
// determined that were not (issue 11: the loose-only twin with two seeds per point).
namespace grainfit::calibrate {

/// Regularised incomplete beta function I_x(a, b), a, b > 0, 0 <= x <= 1.
double incomplete_beta(double a, double b, double x);

/// P(F <= f) for F ~ F(d1, d2); d1, d2 > 0 (real-valued degrees of freedom allowed).
double f_cdf(double f, double d1, double d2);

/// The p-quantile of F(d1, d2), 0 < p < 1, to a relative 1e-10. Large d2 tends to chi2(d1)/d1.
double f_quantile(double p, double d1, double d2);

/// Regularised lower incomplete gamma function P(a, x), a > 0, x >= 0.
double incomplete_gamma(double a, double x);

/// The p-quantile of chi-square(k), 0 < p < 1, k > 0: the limit of k·F(k, d2) as d2 → ∞.
double chi2_quantile(double p, double k);

}  // namespace grainfit::calibrate
