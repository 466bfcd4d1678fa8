#include "grainfit/calibrate/stages.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

namespace grainfit::calibrate {
namespace {

class Procedure {
 public:
  Procedure(const CalibrationConfig& c, Evaluator& e) : c_(c), e_(e) {
    // The final run at the fitted parameters, the extra seeds and the validation tests.
    reserve_ = 1 + c.fidelity.uncertainty_seeds + static_cast<int>(c.validations.size());
  }

  CalibrationResult run() {
    CalibrationResult out;
    const LabMetrics lab = lab_metrics(c_.calibration, c_.residual_from_pct);
    out.target_phi_residual_deg = lab.phi_residual_deg;
    Params p;
    p.phi_c_deg = std::clamp(30.0, c_.phi_c_deg.lo, c_.phi_c_deg.hi);  // §4.1: φc "arbitrarily" 30°
    p.knob = 0;
    p.eta_r = stage_eta(p, lab.phi_residual_deg, out);
    double knob_span = 0.5, phi_span = 5.0;
    for (int pass = 0; pass < c_.optimiser.iterations; ++pass) {
      const Params before = p;
      p.knob = stage_1d(p, &Params::knob, -1.0, 1.0, knob_span, "density");
      p.phi_c_deg = stage_1d(p, &Params::phi_c_deg, c_.phi_c_deg.lo, c_.phi_c_deg.hi, phi_span, "phi_c");
      bool settled = std::abs(p.knob - before.knob) < c_.optimiser.knob_tolerance &&
                     std::abs(p.phi_c_deg - before.phi_c_deg) < c_.optimiser.phi_c_tolerance_deg;
      // φ0 should not depend on density or φc (> 15°), but a finite sample and a test that ends
      // short of the critical state leave some; one secant step on ηr (stage 1's slope) keeps
      // the residual angle on target while stages 2-3 move. Every point of the pass shares ηr,
      // so their φ0 values are replicates: their mean is far less noisy than any single run.
      double phi0_mean = 0;
      for (double v : phi0_this_pass_) phi0_mean += v / phi0_this_pass_.size();
      const double slope = phi0_fit_.slope(p.eta_r);
      const double drift = phi0_mean - lab.phi_residual_deg;
      const double noise = phi0_this_pass_.size() > 1 ? std_dev(phi0_this_pass_) / std::sqrt(phi0_this_pass_.size()) : 0;
      if (!phi0_this_pass_.empty() && slope > 0 && std::abs(drift) > std::max(c_.optimiser.phi0_tolerance_deg, 2 * noise)) {
        const double eta = std::clamp(p.eta_r - drift / slope, c_.eta_r.lo, c_.eta_r.hi);
        note("phi_0 over this pass averages " + num(phi0_mean) + " deg (" + std::to_string(phi0_this_pass_.size()) +
             " runs): eta_r " + num(p.eta_r) + " -> " + num(eta));
        p.eta_r = eta;
        settled = false;
      }
      phi0_this_pass_.clear();
      note("pass " + std::to_string(pass + 1) + ": knob " + num(p.knob) + ", phi_c " + num(p.phi_c_deg) + " deg" +
           (settled ? " (changes below tolerances)" : ""));
      if (settled || budget_left() <= 0) break;
      knob_span *= 0.5;
      phi_span *= 0.5;
    }
    out.fitted = p;
    out.preparation = knob_to_preparation(c_.knob(), p);
    // Final: the fitted parameters with more sample seeds, and every validation test.
    std::vector<EvalRequest> final_batch{request(p, "final", c_.sample.seed)};
    for (int s = 1; s <= c_.fidelity.uncertainty_seeds; ++s) final_batch.push_back(request(p, "uncertainty", c_.sample.seed + s));
    for (const LabTest& v : c_.validations) {
      EvalRequest r = request(p, "validation", c_.sample.seed);
      r.test = &v;
      final_batch.push_back(r);
    }
    const std::vector<EvalResult> res = evaluate(final_batch);
    out.calibration = res[0];
    for (int s = 1; s <= c_.fidelity.uncertainty_seeds; ++s) out.seed_runs.push_back(res[s]);
    for (std::size_t v = 0; v < c_.validations.size(); ++v) out.validation_runs.push_back(res[1 + c_.fidelity.uncertainty_seeds + v]);
    out.phi0_of_eta = phi0_fit_;
    out.uncertainty = uncertainty(out);
    out.log = log_;
    out.distinct_evaluations = static_cast<int>(keys_.size());
    out.budget_exhausted = exhausted_;
    return out;
  }

 private:
  EvalRequest request(const Params& p, const std::string& stage, std::uint64_t seed) const {
    EvalRequest r;
    r.params = p;
    r.test = &c_.calibration;
    r.seed = seed;
    r.stage = stage;
    return r;
  }
  std::vector<EvalResult> evaluate(const std::vector<EvalRequest>& batch) {
    for (const EvalRequest& r : batch) keys_.insert(e_.key_of(r));
    return e_.run(batch);
  }
  int budget_left() const { return c_.optimiser.max_evaluations - reserve_ - static_cast<int>(keys_.size()); }
  void note(const std::string& s) {
    log_.push_back(s);
    std::fprintf(stderr, "calibrate: %s\n", s.c_str());
  }
  static std::string num(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.4g", v);
    return b;
  }
  double objective(const EvalResult& r) const { return residuals(r, c_.calibration, c_).objective; }

  // Stage 1: ηr such that φ0(ηr) = φ0 of the experiment, by inverting a surrogate of φ0(ηr).
  double stage_eta(Params p, double target, CalibrationResult& out) {
    (void)out;
    note("stage 1: eta_r for phi_0 = " + num(target) + " deg (phi_c " + num(p.phi_c_deg) + ", no adhesion or lubrication)");
    const double lo = c_.eta_r.lo, hi = c_.eta_r.hi, span = hi - lo;
    std::vector<double> xs, ys;
    std::vector<EvalRequest> first;
    for (double f : {0.15, 0.45}) {
      p.eta_r = lo + f * span;
      first.push_back(request(p, "eta_r", c_.sample.seed));
    }
    for (const EvalResult& r : evaluate(first))
      if (r.ok && std::isfinite(r.phi_residual_deg)) xs.push_back(r.params.eta_r), ys.push_back(r.phi_residual_deg);
    double eta = lo + 0.3 * span, previous = std::nan("");
    for (int round = 0; round < 4 && !xs.empty(); ++round) {
      phi0_fit_ = fit_quadratic(xs, ys, xs.size() < 4);
      eta = solve_bounded(phi0_fit_, target, lo, hi, xs.back());
      // Done when an evaluated point hits the target and the surrogate agrees, or when the
      // surrogate's root stops moving: single runs scatter by more than the tolerance at small
      // N, and chasing that scatter only spends evaluations.
      std::size_t best = 0;
      for (std::size_t k = 1; k < xs.size(); ++k)
        if (std::abs(ys[k] - target) < std::abs(ys[best] - target)) best = k;
      if (std::abs(ys[best] - target) < c_.optimiser.phi0_tolerance_deg && std::abs(eta - xs[best]) < 0.02 * span) break;
      if (std::abs(eta - previous) < 0.02 * span) break;
      previous = eta;
      if (budget_left() <= 0) { exhausted_ = true; break; }
      p.eta_r = eta;
      const EvalResult r = evaluate({request(p, "eta_r", c_.sample.seed)})[0];
      if (r.ok && std::isfinite(r.phi_residual_deg)) xs.push_back(eta), ys.push_back(r.phi_residual_deg);
    }
    if (xs.size() >= 2) {
      phi0_fit_ = fit_quadratic(xs, ys, xs.size() < 4);
      eta = solve_bounded(phi0_fit_, target, lo, hi, eta);
    }
    note("stage 1: eta_r = " + num(eta) + " (" + std::to_string(xs.size()) + " DEM points)");
    return eta;
  }

  // Stages 2 and 3: one parameter moved to the minimum of a quadratic surrogate of the misfit,
  // starting from three points around its current value.
  double stage_1d(Params p, double Params::*field, double lo, double hi, double span, const std::string& name) {
    const double centre = p.*field;
    std::vector<double> xs, ys;
    std::vector<EvalRequest> batch;
    std::set<double> seen;
    for (double x : {centre - span, centre, centre + span}) {
      x = std::clamp(x, lo, hi);
      if (!seen.insert(x).second) continue;
      p.*field = x;
      batch.push_back(request(p, name, c_.sample.seed));
    }
    if (budget_left() < static_cast<int>(batch.size())) {
      exhausted_ = true;
      return centre;
    }
    auto keep = [&](const EvalResult& r) {
      const double j = objective(r);
      if (!std::isfinite(j)) return false;  // failed runs are left out
      xs.push_back(r.params.*field);
      ys.push_back(j);
      if (std::isfinite(r.phi_residual_deg)) phi0_this_pass_.push_back(r.phi_residual_deg);
      return true;
    };
    for (const EvalResult& r : evaluate(batch)) keep(r);
    const double tol = field == &Params::knob ? c_.optimiser.knob_tolerance : c_.optimiser.phi_c_tolerance_deg;
    double x_best = centre, previous = centre;
    for (int round = 0; round < 2 && xs.size() >= 2; ++round) {
      const Quadratic q = fit_quadratic(xs, ys);
      double x_new = q.c > 0 ? minimise_bounded(q, lo, hi, centre)
                             : xs[std::min_element(ys.begin(), ys.end()) - ys.begin()];  // no curvature: best point
      // A point within tolerance of one already run would only sample the noise again.
      const bool known = std::any_of(xs.begin(), xs.end(), [&](double x) { return std::abs(x - x_new) < tol; });
      x_best = x_new;
      if (known || budget_left() <= 0) {
        if (!known) exhausted_ = true;
        break;
      }
      p.*field = x_new;
      if (!keep(evaluate({request(p, name, c_.sample.seed)})[0])) break;
      if (std::abs(x_new - previous) < tol) break;
      previous = x_new;
    }
    // The surrogate's minimum over all the stage's points, not the luckiest single run: a
    // minimum over noisy values is biased towards noise (a point 0.001 away in k can differ by
    // 1° in φ0 at 2,000 spheres).
    const Quadratic final_fit = fit_quadratic(xs, ys);
    const std::size_t k = std::min_element(ys.begin(), ys.end()) - ys.begin();
    if (xs.size() >= 3 && final_fit.c > 0) x_best = minimise_bounded(final_fit, lo, hi, x_best);
    else if (!ys.empty()) x_best = xs[k];
    note("stage " + name + ": " + num(x_best) + " (surrogate misfit " + num(final_fit(x_best)) + ", best run " +
         (ys.empty() ? "n/a" : num(ys[k])) + ", " + std::to_string(xs.size()) + " DEM points)");
    if (name == "density") knob_fit_ = final_fit;
    else phi_fit_ = final_fit;
    return x_best;
  }

  ParameterUncertainty uncertainty(const CalibrationResult& out) const {
    ParameterUncertainty u;
    std::vector<const EvalResult*> runs{&out.calibration};
    for (const EvalResult& r : out.seed_runs) runs.push_back(&r);
    auto spread = [&](auto get) {
      double m = 0, s = 0;
      int n = 0;
      for (const EvalResult* r : runs)
        if (r->ok) m += get(*r), ++n;
      if (n < 2) return 0.0;
      m /= n;
      for (const EvalResult* r : runs)
        if (r->ok) s += (get(*r) - m) * (get(*r) - m);
      return std::sqrt(s / (n - 1));
    };
    u.seeds = static_cast<int>(runs.size());
    u.phi_residual_deg = spread([](const EvalResult& r) { return r.phi_residual_deg; });
    u.phi_peak_deg = spread([](const EvalResult& r) { return r.phi_peak_deg; });
    u.n0 = spread([](const EvalResult& r) { return r.n0; });
    u.objective = spread([&](const EvalResult& r) { return objective(r); });
    // A parameter is known to within the change that moves its metric by one seed spread.
    const double slope = std::abs(phi0_fit_.slope(out.fitted.eta_r));
    if (slope > 0) u.eta_r = u.phi_residual_deg / slope;
    if (knob_fit_.c > 0) u.knob = std::sqrt(u.objective / knob_fit_.c);
    if (phi_fit_.c > 0) u.phi_c_deg = std::sqrt(u.objective / phi_fit_.c);
    return u;
  }

  const CalibrationConfig& c_;
  Evaluator& e_;
  int reserve_ = 0;
  std::set<std::string> keys_;
  std::vector<std::string> log_;
  static double std_dev(const std::vector<double>& v) {
    double m = 0, s = 0;
    for (double x : v) m += x / v.size();
    for (double x : v) s += (x - m) * (x - m);
    return v.size() > 1 ? std::sqrt(s / (v.size() - 1)) : 0.0;
  }

  Quadratic phi0_fit_, knob_fit_, phi_fit_;
  std::vector<double> phi0_this_pass_;
  bool exhausted_ = false;
};

}  // namespace

Result<CalibrationResult> run_calibration(const CalibrationConfig& config, Evaluator& evaluator) {
  Procedure p(config, evaluator);
  CalibrationResult r = p.run();
  if (!r.calibration.ok)
    return Status::Error(ErrorCode::kNotConverged, "the fitted parameters failed to run: " + r.calibration.error);
  return r;
}

}  // namespace grainfit::calibrate
