#include "grainfit/calibrate/metrics.hpp"

#include <algorithm>
#include <cmath>

#include "grainfit/calibrate/strain_measure.hpp"
#include "grainfit/measure.hpp"

namespace grainfit::calibrate {
namespace {

// RMS of (simulated − experimental) on the experiment's grid within [lo, hi] % axial strain.
double rms_on_grid(const std::vector<double>& sim_x, const std::vector<double>& sim_y,
                   const std::vector<double>& exp_x, const std::vector<double>& exp_y, double lo, double hi) {
  if (sim_y.empty() || exp_y.empty()) return std::nan("");
  const std::vector<double> s = resample(sim_x, sim_y, exp_x);
  double sum = 0;
  int n = 0;
  for (std::size_t k = 0; k < exp_x.size(); ++k) {
    if (exp_x[k] < lo || exp_x[k] > hi || !std::isfinite(s[k]) || !std::isfinite(exp_y[k])) continue;
    sum += (s[k] - exp_y[k]) * (s[k] - exp_y[k]);
    ++n;
  }
  return n ? std::sqrt(sum / n) : std::nan("");
}

// Least-squares slope of y(x) over the points where both are finite; NaN with fewer than 3.
double slope(const std::vector<double>& x, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (std::size_t k = 0; k < x.size() && k < y.size(); ++k) {
    if (!std::isfinite(x[k]) || !std::isfinite(y[k])) continue;
    sx += x[k], sy += y[k], sxx += x[k] * x[k], sxy += x[k] * y[k], ++n;
  }
  if (n < 3) return std::nan("");
  const double d = n * sxx - sx * sx;
  return d > 0 ? (n * sxy - sx * sy) / d : std::nan("");
}

}  // namespace

LabMetrics lab_metrics(const LabTest& t, const CalibrationConfig& c) {
  LabMetrics m;
  double s1 = 0, s3 = 0;
  int n = 0;
  double ev_lo = 0, ev_hi = 0;
  std::vector<double> win_x, win_phi, win_ev;
  for (std::size_t k = 0; k < t.eps_a_pct.size(); ++k) {
    const double q = t.q_kPa.empty() ? std::nan("") : t.q_kPa[k];
    if (!std::isfinite(q)) continue;
    double sigma3 = t.Pc_kPa;
    if (!t.sigma3_kPa.empty() && std::isfinite(t.sigma3_kPa[k])) sigma3 = t.sigma3_kPa[k];
    else if (!t.drained() && !t.p_kPa.empty() && std::isfinite(t.p_kPa[k])) sigma3 = t.p_kPa[k] - q / 3;
    const double sigma1 = sigma3 + q;
    const double phi = mobilised_friction_deg(sigma1, sigma3);
    m.phi_peak_deg = std::max(m.phi_peak_deg, phi);
    m.q_peak_kPa = std::max(m.q_peak_kPa, q);
    const double ev = !t.eps_v_pct.empty() ? t.eps_v_pct[k] : std::nan("");
    if (t.eps_a_pct[k] >= c.residual_from_pct) {
      s1 += sigma1, s3 += sigma3, ++n;
      win_x.push_back(t.eps_a_pct[k]);
      win_phi.push_back(phi);
      win_ev.push_back(ev);
    }
    if (std::isfinite(ev)) {
      ev_lo = std::min(ev_lo, ev);
      ev_hi = std::max(ev_hi, ev);
    }
  }
  m.phi_residual_deg = n ? mobilised_friction_deg(s1 / n, s3 / n) : std::nan("");
  m.eps_v_range_pct = ev_hi - ev_lo;
  m.window_points = n;
  if (n >= 3) {
    m.window_phi_change_deg = std::abs(slope(win_x, win_phi)) * (win_x.back() - win_x.front());
    m.window_dilatancy = t.drained() ? std::abs(slope(win_x, win_ev)) : 0.0;
    m.steady = t.drained() && m.window_phi_change_deg < c.optimiser.steady_phi_change_deg &&
               m.window_dilatancy < c.optimiser.steady_dilatancy;
  }
  return m;
}

SimCurve in_test_measure(const EvalResult& sim, const LabTest& t) {
  SimCurve s;
  s.q_kPa = sim.q_kPa;
  s.p_kPa = sim.p_kPa;
  s.eps_a_pct.reserve(sim.eps_a_pct.size());
  for (double e : sim.eps_a_pct) s.eps_a_pct.push_back(to_measure_pct(e, t.strain_measure));
  for (double e : sim.eps_v_pct) s.eps_v_pct.push_back(to_measure_pct(e, t.strain_measure));
  return s;
}

SimMetrics sim_metrics(const EvalResult& sim, const LabTest& t, const CalibrationConfig& c) {
  SimMetrics m;
  if (!sim.ok || sim.prepare_only) return m;
  const SimCurve s = in_test_measure(sim, t);
  double s1 = 0, s3 = 0, peak = 0;
  int n = 0;
  for (std::size_t k = 0; k < s.eps_a_pct.size() && k < s.q_kPa.size() && k < s.p_kPa.size(); ++k) {
    // The test's own range only: a simulation run past the test's last point must not find a
    // peak the test could not have shown.
    if (s.eps_a_pct[k] > t.eps_a_max_pct + 1e-9) break;
    const double sigma3 = s.p_kPa[k] - s.q_kPa[k] / 3, sigma1 = sigma3 + s.q_kPa[k];
    if (!(sigma3 > 0)) continue;
    peak = std::max(peak, mobilised_friction_deg(sigma1, sigma3));
    if (s.eps_a_pct[k] >= c.residual_from_pct) s1 += sigma1, s3 += sigma3, ++n;
  }
  m.phi_peak_deg = peak;
  if (n) m.phi_residual_deg = mobilised_friction_deg(s1 / n, s3 / n);
  return m;
}

Residuals residuals(const EvalResult& sim, const LabTest& t, const CalibrationConfig& c) {
  Residuals r;
  const LabMetrics lab = lab_metrics(t, c);
  r.n0_sim = sim.n0;
  if (t.n0) r.n0_exp = *t.n0;
  if (!sim.ok) {
    r.objective = std::numeric_limits<double>::infinity();
    return r;
  }
  const SimCurve s = in_test_measure(sim, t);
  const SimMetrics sm = sim_metrics(sim, t, c);
  // Friction angles compare drained paths; on an undrained path that liquefies, q/p is 0/0.
  r.phi_peak_error_deg = t.drained() ? sm.phi_peak_deg - lab.phi_peak_deg : std::nan("");
  r.phi_residual_error_deg = t.drained() ? sm.phi_residual_deg - lab.phi_residual_deg : std::nan("");
  const double lo = c.strain_range_pct.lo, hi = c.strain_range_pct.hi;
  r.rms_q_rel = rms_on_grid(s.eps_a_pct, s.q_kPa, t.eps_a_pct, t.q_kPa, lo, hi) / std::max(1e-9, lab.q_peak_kPa);
  if (t.drained()) {
    r.rms_eps_v_pct = rms_on_grid(s.eps_a_pct, s.eps_v_pct, t.eps_a_pct, t.eps_v_pct, lo, hi);
    r.objective = r.rms_q_rel + r.rms_eps_v_pct / std::max(0.5, lab.eps_v_range_pct);
  } else {
    r.rms_p_rel = rms_on_grid(s.eps_a_pct, s.p_kPa, t.eps_a_pct, t.p_kPa, lo, hi) / t.Pc_kPa;
    r.objective = r.rms_q_rel + r.rms_p_rel;
  }
  if (!std::isfinite(r.objective)) r.objective = std::numeric_limits<double>::infinity();
  return r;
}

}  // namespace grainfit::calibrate
