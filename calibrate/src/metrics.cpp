#include "grainfit/calibrate/metrics.hpp"

#include <algorithm>
#include <cmath>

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

}  // namespace

LabMetrics lab_metrics(const LabTest& t, double residual_from_pct) {
  LabMetrics m;
  double s1 = 0, s3 = 0;
  int n = 0;
  double ev_lo = 0, ev_hi = 0;
  for (std::size_t k = 0; k < t.eps_a_pct.size(); ++k) {
    const double q = t.q_kPa.empty() ? std::nan("") : t.q_kPa[k];
    if (!std::isfinite(q)) continue;
    double sigma3 = t.Pc_kPa;
    if (t.kind != "drained" && !t.p_kPa.empty() && std::isfinite(t.p_kPa[k])) sigma3 = t.p_kPa[k] - q / 3;
    const double sigma1 = sigma3 + q;
    m.phi_peak_deg = std::max(m.phi_peak_deg, mobilised_friction_deg(sigma1, sigma3));
    m.q_peak_kPa = std::max(m.q_peak_kPa, q);
    if (t.eps_a_pct[k] >= residual_from_pct) s1 += sigma1, s3 += sigma3, ++n;
    if (!t.eps_v_pct.empty() && std::isfinite(t.eps_v_pct[k])) {
      ev_lo = std::min(ev_lo, t.eps_v_pct[k]);
      ev_hi = std::max(ev_hi, t.eps_v_pct[k]);
    }
  }
  m.phi_residual_deg = n ? mobilised_friction_deg(s1 / n, s3 / n) : std::nan("");
  m.eps_v_range_pct = ev_hi - ev_lo;
  return m;
}

Residuals residuals(const EvalResult& sim, const LabTest& t, const CalibrationConfig& c) {
  Residuals r;
  const LabMetrics lab = lab_metrics(t, c.residual_from_pct);
  r.n0_sim = sim.n0;
  if (t.n0) r.n0_exp = *t.n0;
  if (!sim.ok) {
    r.objective = std::numeric_limits<double>::infinity();
    return r;
  }
  // Friction angles compare drained paths; on an undrained path that liquefies, q/p is 0/0.
  r.phi_peak_error_deg = t.kind == "drained" ? sim.phi_peak_deg - lab.phi_peak_deg : std::nan("");
  r.phi_residual_error_deg = t.kind == "drained" ? sim.phi_residual_deg - lab.phi_residual_deg : std::nan("");
  const double lo = c.strain_range_pct.lo, hi = c.strain_range_pct.hi;
  r.rms_q_rel = rms_on_grid(sim.eps_a_pct, sim.q_kPa, t.eps_a_pct, t.q_kPa, lo, hi) / std::max(1e-9, lab.q_peak_kPa);
  if (t.kind == "drained") {
    r.rms_eps_v_pct = rms_on_grid(sim.eps_a_pct, sim.eps_v_pct, t.eps_a_pct, t.eps_v_pct, lo, hi);
    r.objective = r.rms_q_rel + r.rms_eps_v_pct / std::max(0.5, lab.eps_v_range_pct);
  } else {
    r.rms_p_rel = rms_on_grid(sim.eps_a_pct, sim.p_kPa, t.eps_a_pct, t.p_kPa, lo, hi) / t.Pc_kPa;
    r.objective = r.rms_q_rel + r.rms_p_rel;
  }
  if (!std::isfinite(r.objective)) r.objective = std::numeric_limits<double>::infinity();
  return r;
}

}  // namespace grainfit::calibrate
