#include "grainfit/calibrate/seed_mean.hpp"

#include <algorithm>
#include <string>

namespace grainfit::calibrate {

std::uint64_t sub_seed(std::uint64_t seed, int j) {
  return j <= 0 ? seed : seed + (static_cast<std::uint64_t>(j) << 32);
}

namespace {

/// y(x) of a curve sampled at xs (increasing), linear between samples, held beyond the ends.
double interpolate(const std::vector<double>& xs, const std::vector<double>& ys, double x) {
  if (xs.empty() || ys.size() != xs.size()) return 0;
  if (x <= xs.front()) return ys.front();
  if (x >= xs.back()) return ys.back();
  const std::size_t i = static_cast<std::size_t>(std::upper_bound(xs.begin(), xs.end(), x) - xs.begin());
  const double x0 = xs[i - 1], x1 = xs[i];
  const double w = x1 > x0 ? (x - x0) / (x1 - x0) : 0.0;
  return ys[i - 1] + w * (ys[i] - ys[i - 1]);
}

}  // namespace

EvalResult mean_of_seeds(const std::vector<EvalResult>& runs) {
  if (runs.empty()) return {};
  EvalResult m = runs.front();
  if (runs.size() == 1) return m;
  m.key += "-x" + std::to_string(runs.size());
  for (std::size_t j = 1; j < runs.size(); ++j) {
    const EvalResult& r = runs[j];
    m.wall_s += r.wall_s;
    m.steps += r.steps;
    m.from_cache = m.from_cache && r.from_cache;
    if (m.ok && !r.ok) {
      m.ok = false;
      m.error = "seed " + std::to_string(r.seed) + ": " + r.error;
    }
  }
  if (!m.ok) {
    if (!runs.front().ok) m.error = "seed " + std::to_string(runs.front().seed) + ": " + runs.front().error;
    return m;
  }
  const double n = static_cast<double>(runs.size());
  auto mean = [&](double EvalResult::*field) {
    double s = 0;
    for (const EvalResult& r : runs) s += r.*field;  // in seed order: a fixed sum
    return s / n;
  };
  m.n_after_compaction = mean(&EvalResult::n_after_compaction);
  m.n0 = mean(&EvalResult::n0);
  m.phi_peak_deg = mean(&EvalResult::phi_peak_deg);
  m.phi_residual_deg = mean(&EvalResult::phi_residual_deg);  // NaN if any run had none
  m.max_contraction_pct = mean(&EvalResult::max_contraction_pct);
  m.q_peak_kPa = mean(&EvalResult::q_peak_kPa);
  for (const EvalResult& r : runs) {  // the worst seed's health, not the mean's
    m.max_servo_error_pct = std::max(m.max_servo_error_pct, r.max_servo_error_pct);
    m.max_isochoric_error = std::max(m.max_isochoric_error, r.max_isochoric_error);
  }
  const std::vector<double>& grid = runs.front().eps_a_pct;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    double q = 0, ev = 0, p = 0;
    for (const EvalResult& r : runs) {
      q += interpolate(r.eps_a_pct, r.q_kPa, grid[i]);
      ev += interpolate(r.eps_a_pct, r.eps_v_pct, grid[i]);
      p += interpolate(r.eps_a_pct, r.p_kPa, grid[i]);
    }
    if (i < m.q_kPa.size()) m.q_kPa[i] = q / n;
    if (i < m.eps_v_pct.size()) m.eps_v_pct[i] = ev / n;
    if (i < m.p_kPa.size()) m.p_kPa[i] = p / n;
  }
  return m;
}

}  // namespace grainfit::calibrate
