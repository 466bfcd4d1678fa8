#include "grainfit/calibrate/identifiability.hpp"

#include "grainfit/calibrate/f_distribution.hpp"

#include <algorithm>
#include <cstdio>

namespace grainfit::calibrate {

double pooled_sd(const std::vector<std::vector<double>>& sets, int* dof) {
  double ss = 0;
  int n = 0;
  for (const auto& s : sets) {
    std::vector<double> v;
    for (double x : s)
      if (std::isfinite(x)) v.push_back(x);
    if (v.size() < 2) continue;
    double m = 0;
    for (double x : v) m += x / v.size();
    for (double x : v) ss += (x - m) * (x - m);
    n += static_cast<int>(v.size()) - 1;
  }
  if (dof) *dof = n;
  return n > 0 ? std::sqrt(ss / n) : std::nan("");
}

double PeakModel::best_phi_c() const {
  double ab = 0, bb = 0;
  for (const PeakLine& l : lines) ab += l.a * l.b, bb += l.b * l.b;
  return bb > 0 ? centre - ab / bb : std::nan("");
}

double PeakModel::chi2(double sigma) const {
  double t = 0;
  for (const PeakLine& l : lines) t += l.b * l.b * l.sxx;
  return sigma > 0 ? t / (sigma * sigma) : std::nan("");
}

double PeakModel::sensitivity() const {
  double bb = 0;
  for (const PeakLine& l : lines) bb += l.b * l.b;
  return std::sqrt(bb);
}

PeakModel fit_peak_model(const std::vector<std::size_t>& tests, const std::vector<std::vector<double>>& phi_c,
                         const std::vector<std::vector<double>>& error, double centre) {
  PeakModel m;
  m.centre = centre;
  for (std::size_t i = 0; i < tests.size(); ++i) {
    std::vector<double> x, y;
    for (std::size_t k = 0; k < phi_c[i].size(); ++k)
      if (std::isfinite(error[i][k])) x.push_back(phi_c[i][k] - centre), y.push_back(error[i][k]);
    if (x.size() < 2) continue;
    double mx = 0, my = 0;
    for (std::size_t k = 0; k < x.size(); ++k) mx += x[k] / x.size(), my += y[k] / x.size();
    double sxx = 0, sxy = 0;
    for (std::size_t k = 0; k < x.size(); ++k) sxx += (x[k] - mx) * (x[k] - mx), sxy += (x[k] - mx) * (y[k] - my);
    if (!(sxx > 0)) continue;
    PeakLine l;
    l.test = tests[i];
    l.b = sxy / sxx;
    l.a = my - l.b * mx;
    l.sxx = sxx;
    l.points = static_cast<int>(x.size());
    m.lines.push_back(l);
  }
  return m;
}

double slope_threshold(int lines, int noise_dof) {
  if (lines <= 0) return std::nan("");
  return noise_dof > 0 ? lines * f_quantile(kDeterminedLevel, lines, noise_dof) : chi2_quantile(kDeterminedLevel, lines);
}

int satterthwaite_dof(double seed_sd, int seed_dof, double total_sd) {
  if (!(seed_sd > 0) || seed_dof <= 0 || !std::isfinite(total_sd)) return 0;
  const double ratio = (total_sd * total_sd) / (seed_sd * seed_sd);
  return static_cast<int>(std::min(1e6, seed_dof * ratio * ratio));
}

double t_threshold(int noise_dof) { return std::sqrt(slope_threshold(1, noise_dof)); }

void flag_edges(ParameterAssessment& a, double bracket_lo, double bracket_hi) {
  const double tol = 0.01 * (a.hi - a.lo);
  char b[160];
  if (a.value <= a.lo + tol) {
    std::snprintf(b, sizeof b, "at its lower bound %g", a.lo);
    a.flags.push_back(b);
  } else if (a.value >= a.hi - tol) {
    std::snprintf(b, sizeof b, "at its upper bound %g", a.hi);
    a.flags.push_back(b);
  } else if (std::isfinite(bracket_lo) && std::isfinite(bracket_hi) &&
             (a.value <= bracket_lo + tol || a.value >= bracket_hi - tol)) {
    std::snprintf(b, sizeof b, "at the edge of its last search bracket [%.4g, %.4g]", bracket_lo, bracket_hi);
    a.flags.push_back(b);
  }
}

}  // namespace grainfit::calibrate
