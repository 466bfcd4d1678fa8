#include "grainfit/calibrate/f_distribution.hpp"

#include <cmath>
#include <limits>

namespace grainfit::calibrate {
namespace {

// Continued fraction for I_x(a, b) (the even/odd form, evaluated by the modified Lentz method);
// converges quickly for x < (a + 1) / (a + b + 2).
double beta_fraction(double a, double b, double x) {
  constexpr double tiny = 1e-300;
  double c = 1, d = 1 - (a + b) * x / (a + 1);
  if (std::abs(d) < tiny) d = tiny;
  d = 1 / d;
  double h = d;
  for (int m = 1; m <= 500; ++m) {
    const double m2 = 2.0 * m;
    double num = m * (b - m) * x / ((a + m2 - 1) * (a + m2));
    d = 1 + num * d;
    c = 1 + num / c;
    if (std::abs(d) < tiny) d = tiny;
    if (std::abs(c) < tiny) c = tiny;
    d = 1 / d;
    h *= d * c;
    num = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1));
    d = 1 + num * d;
    c = 1 + num / c;
    if (std::abs(d) < tiny) d = tiny;
    if (std::abs(c) < tiny) c = tiny;
    d = 1 / d;
    const double step = d * c;
    h *= step;
    if (std::abs(step - 1) < 1e-15) break;
  }
  return h;
}

// P(a, x) by its power series (x < a + 1) or Q(a, x) by its continued fraction (Lentz).
double gamma_series(double a, double x) {
  double term = 1 / a, sum = term;
  for (int n = 1; n < 1000 && std::abs(term) > 1e-16 * std::abs(sum); ++n) term *= x / (a + n), sum += term;
  return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}
double gamma_fraction(double a, double x) {
  constexpr double tiny = 1e-300;
  double b = x + 1 - a, c = 1 / tiny, d = 1 / b, h = d;
  for (int i = 1; i < 1000; ++i) {
    const double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1 / d;
    const double step = d * c;
    h *= step;
    if (std::abs(step - 1) < 1e-15) break;
  }
  return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

// The p-quantile of a monotone CDF on [0, ∞) by doubling, then bisection: slow but it cannot
// fail, and a calibration asks for a few.
template <class Cdf>
double quantile_of(Cdf cdf, double p) {
  double lo = 0, hi = 1;
  while (cdf(hi) < p) {
    lo = hi, hi *= 2;
    if (hi > 1e300) return std::numeric_limits<double>::infinity();
  }
  for (int i = 0; i < 200 && hi - lo > 1e-10 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (cdf(mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

double incomplete_gamma(double a, double x) {
  if (!(a > 0) || !(x >= 0)) return std::numeric_limits<double>::quiet_NaN();
  if (x == 0) return 0;
  if (std::isinf(x)) return 1;
  return x < a + 1 ? gamma_series(a, x) : 1 - gamma_fraction(a, x);
}

double chi2_quantile(double p, double k) {
  if (!(p > 0) || !(p < 1) || !(k > 0)) return std::numeric_limits<double>::quiet_NaN();
  return quantile_of([&](double x) { return incomplete_gamma(k / 2, x / 2); }, p);
}

double incomplete_beta(double a, double b, double x) {
  if (!(a > 0) || !(b > 0) || !(x >= 0) || !(x <= 1)) return std::numeric_limits<double>::quiet_NaN();
  if (x == 0 || x == 1) return x;
  const double log_front = std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  const double front = std::exp(log_front);
  if (x < (a + 1) / (a + b + 2)) return front * beta_fraction(a, b, x) / a;
  return 1 - front * beta_fraction(b, a, 1 - x) / b;  // the symmetry I_x(a,b) = 1 − I_{1−x}(b,a)
}

double f_cdf(double f, double d1, double d2) {
  if (!(d1 > 0) || !(d2 > 0) || std::isnan(f)) return std::numeric_limits<double>::quiet_NaN();
  if (f <= 0) return 0;
  if (std::isinf(f)) return 1;
  return incomplete_beta(d1 / 2, d2 / 2, d1 * f / (d1 * f + d2));
}

double f_quantile(double p, double d1, double d2) {
  if (!(p > 0) || !(p < 1) || !(d1 > 0) || !(d2 > 0)) return std::numeric_limits<double>::quiet_NaN();
  return quantile_of([&](double f) { return f_cdf(f, d1, d2); }, p);
}

}  // namespace grainfit::calibrate
