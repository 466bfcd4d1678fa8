#include "grainfit/calibrate/number_text.hpp"
#include "grainfit/calibrate/stages.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <utility>

namespace grainfit::calibrate {
namespace {

double mean(const std::vector<double>& v) {
  double s = 0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += x, ++n;
  return n ? s / n : std::nan("");
}

// Least-squares line y = a + b·x; b = NaN with fewer than two distinct x.
struct Line {
  double a = std::nan(""), b = std::nan("");
  double operator()(double x) const { return a + b * x; }
};
Line fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<double> xs, ys;
  for (std::size_t k = 0; k < x.size(); ++k)
    if (std::isfinite(x[k]) && std::isfinite(y[k])) xs.push_back(x[k]), ys.push_back(y[k]);
  Line l;
  if (xs.empty()) return l;
  const double mx = mean(xs), my = mean(ys);
  double sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < xs.size(); ++k) sxx += (xs[k] - mx) * (xs[k] - mx), sxy += (xs[k] - mx) * (ys[k] - my);
  l.b = sxx > 0 ? sxy / sxx : std::nan("");
  l.a = std::isfinite(l.b) ? my - l.b * mx : my;
  return l;
}

class Procedure {
 public:
  Procedure(const CalibrationConfig& c, Evaluator& e) : c_(c), e_(e) {
    const int U = c.fidelity.uncertainty_seeds;
    const int n_cal = static_cast<int>(c.calibration_tests().size());
    reserve_ = static_cast<int>(c.tests.size()) + U * n_cal;
    for (const LabTest& t : c.tests) lab_.push_back(lab_metrics(t, c));
    knob_.assign(c.groups.size(), 0.0);
    out_.groups.resize(c.groups.size());
    for (std::size_t g = 0; g < c.groups.size(); ++g) out_.groups[g].name = c.groups[g].name;
    // Each point of the budget is seeds_per_point DEM runs.
    e_.set_budget(max_evaluations() * c.fidelity.seeds_per_point);
  }

  CalibrationResult run() {
    choose_windows();
    phi_c_ = std::clamp(30.0, c_.phi_c_deg.lo, c_.phi_c_deg.hi);  // §4.1: φc "arbitrarily" 30°
    eta_ = stage_eta();
    probe_noise();
    scan_densities();
    double knob_span = 0.5, phi_span = 5.0;
    for (int pass = 0; pass < c_.optimiser.iterations; ++pass) {
      const std::vector<double> knobs_before = knob_;
      const double phi_before = phi_c_;
      phi0_errors_.clear();
      stage_density(knob_span);
      stage_phi_c(phi_span);
      bool settled = std::abs(phi_c_ - phi_before) < c_.optimiser.phi_c_tolerance_deg;
      for (std::size_t g = 0; g < knob_.size(); ++g)
        settled = settled && std::abs(knob_[g] - knobs_before[g]) < c_.optimiser.knob_tolerance;
      if (correct_eta_drift()) settled = false;
      std::string ks;
      for (std::size_t g = 0; g < knob_.size(); ++g)
        if (c_.groups[g].has_calibration_tests) ks += " " + c_.groups[g].name + " k " + number_text(knob_[g]) + ",";
      note("pass " + std::to_string(pass + 1) + ":" + ks + " phi_c " + number_text(phi_c_) + " deg, eta_r " + number_text(eta_) +
           (settled ? " (changes below tolerances)" : ""));
      if (settled || budget_left() <= 0) break;
      knob_span *= 0.5;
      phi_span *= 0.5;
    }
    predict_groups();
    final_runs();
    assess();
    out_.eta_r = eta_;
    out_.phi_c_deg = phi_c_;
    out_.log = log_;
    out_.distinct_evaluations = static_cast<int>(shear_keys_.size());
    out_.preparation_only_evaluations = static_cast<int>(prep_keys_.size());
    out_.budget_exhausted = exhausted_;
    return out_;
  }

 private:
  // --- requests ---------------------------------------------------------------------------------
  Params params(double knob) const { return {eta_, knob, phi_c_}; }
  EvalRequest shear(std::size_t t, const Params& p, const std::string& stage, std::uint64_t seed) const {
    EvalRequest r;
    r.params = p;
    r.test = &c_.tests[t];
    r.knob = out_.groups[c_.tests[t].group].knob;
    r.seed = seed;
    r.stage = stage;
    r.group = c_.groups[c_.tests[t].group].name;
    return r;
  }
  EvalRequest compaction(std::size_t g, const Params& p, const std::string& stage) const {
    EvalRequest r = shear(reference_test(g), p, stage, c_.sample.seed);
    r.prepare_only = true;
    return r;
  }
  // The test whose pressure is the group's reference: its first calibration test, else its first.
  std::size_t reference_test(std::size_t g) const {
    for (std::size_t t : c_.groups[g].tests)
      if (c_.tests[t].calibration()) return t;
    return c_.groups[g].tests.front();
  }
  std::vector<EvalResult> evaluate(const std::vector<EvalRequest>& batch) {
    for (const EvalRequest& r : batch) (r.prepare_only ? prep_keys_ : shear_keys_).insert(e_.key_of(r));
    return e_.run(batch);
  }
  int budget_left() const { return max_evaluations() - reserve_ - static_cast<int>(shear_keys_.size()); }
  int max_evaluations() const {
    if (c_.optimiser.max_evaluations > 0) return c_.optimiser.max_evaluations;
    return 24 * static_cast<int>(c_.calibration_tests().size()) + reserve_;
  }
  bool affordable(std::size_t shear_runs) {
    if (budget_left() >= static_cast<int>(shear_runs)) return true;
    exhausted_ = true;
    return false;
  }
  void note(const std::string& s) {
    log_.push_back(s);
    std::fprintf(stderr, "calibrate: %s\n", s.c_str());
  }
  std::vector<std::size_t> calibration_tests_of(std::size_t g) const {
    std::vector<std::size_t> out;
    for (std::size_t t : c_.groups[g].tests)
      if (c_.tests[t].calibration()) out.push_back(t);
    return out;
  }
  bool stage1_test(std::size_t t) const {
    for (const SteadyWindow& w : out_.windows)
      if (w.test == t) return w.used;
    return false;
  }
  // Remember φ0 − target of the stage-1 tests in every run of a pass (see correct_eta_drift).
  void record_phi0(std::size_t t, const EvalResult& r) {
    if (!stage1_test(t) || !r.ok) return;
    const double e = sim_metrics(r, c_.tests[t], c_).phi_residual_deg - lab_[t].phi_residual_deg;
    if (std::isfinite(e)) phi0_errors_.push_back(e);
  }

  // --- stage 1: ηr from the steady residual windows -----------------------------------------------
  void choose_windows() {
    double best = 1e300;
    for (std::size_t t : c_.calibration_tests()) {
      const LabMetrics& m = lab_[t];
      if (!c_.tests[t].drained() || m.window_points < 3) continue;
      SteadyWindow w{t, m.phi_residual_deg, m.window_phi_change_deg, m.window_dilatancy, m.steady, m.steady};
      out_.windows.push_back(w);
      best = std::min(best, unsteadiness(w));
    }
    bool any_steady = false;
    for (const SteadyWindow& w : out_.windows) any_steady = any_steady || w.steady;
    if (!any_steady) {
      // None steady: the most nearly steady ones (within 1.5× the best score), and the
      // uncertainty of the target grows by how much φ still moves across their windows.
      for (SteadyWindow& w : out_.windows)
        if (unsteadiness(w) <= 1.5 * best) {
          w.used = true;
          out_.unsteady_phi_uncertainty_deg = std::max(out_.unsteady_phi_uncertainty_deg, w.phi_change_deg);
        }
    }
    std::vector<double> targets;
    std::string used;
    for (const SteadyWindow& w : out_.windows)
      if (w.used) targets.push_back(w.phi_residual_deg), used += " " + c_.tests[w.test].name;
    out_.target_phi_residual_deg = mean(targets);
    note(std::string(any_steady ? "stage 1 uses the steady residual windows of" :
                                  "no residual window is steady (phi still moving or the sample still changing volume); "
                                  "stage 1 uses the most nearly steady:") +
         used + " (target phi_0 " + number_text(out_.target_phi_residual_deg) + " deg" +
         (any_steady ? "" : ", +-" + number_text(out_.unsteady_phi_uncertainty_deg) + " deg added to its uncertainty") + ")");
  }
  double unsteadiness(const SteadyWindow& w) const {
    return std::max(w.phi_change_deg / c_.optimiser.steady_phi_change_deg, w.dilatancy / c_.optimiser.steady_dilatancy);
  }
  std::vector<std::size_t> stage1_tests() const {
    std::vector<std::size_t> out;
    for (const SteadyWindow& w : out_.windows)
      if (w.used) out.push_back(w.test);
    return out;
  }
  // Mean φ0 error of the stage-1 tests at ηr (plain compaction, φc = 30°).
  double stage1_error(const std::vector<EvalResult>& res, const std::vector<std::size_t>& tests) const {
    std::vector<double> e;
    for (std::size_t k = 0; k < res.size(); ++k)
      if (res[k].ok) e.push_back(sim_metrics(res[k], c_.tests[tests[k]], c_).phi_residual_deg - lab_[tests[k]].phi_residual_deg);
    return mean(e);
  }
  double stage_eta() {
    const std::vector<std::size_t> tests = stage1_tests();
    if (tests.empty()) {
      note("stage 1: no drained calibration test has a residual window of 3 points or more; eta_r stays at " +
           number_text(c_.eta_r.lo + 0.3 * (c_.eta_r.hi - c_.eta_r.lo)));
      return c_.eta_r.lo + 0.3 * (c_.eta_r.hi - c_.eta_r.lo);
    }
    note("stage 1: eta_r for phi_0 = " + number_text(out_.target_phi_residual_deg) + " deg (phi_c " + number_text(phi_c_) +
         ", no adhesion or lubrication)");
    const double lo = c_.eta_r.lo, hi = c_.eta_r.hi, span = hi - lo;
    std::vector<double>& xs = out_.eta_points;
    std::vector<double>& ys = out_.phi0_points;  // the target plus the mean φ0 error: a φ0 on the target's scale
    auto run_at = [&](const std::vector<double>& etas) {
      std::vector<EvalRequest> batch;
      for (double eta : etas)
        for (std::size_t t : tests) batch.push_back(shear(t, {eta, 0.0, phi_c_}, "eta_r", c_.sample.seed));
      const std::vector<EvalResult> res = evaluate(batch);
      for (std::size_t k = 0; k < etas.size(); ++k) {
        const std::vector<EvalResult> part(res.begin() + k * tests.size(), res.begin() + (k + 1) * tests.size());
        const double err = stage1_error(part, tests);
        if (std::isfinite(err)) xs.push_back(etas[k]), ys.push_back(out_.target_phi_residual_deg + err);
      }
    };
    run_at({lo + 0.15 * span, lo + 0.45 * span});
    const double target = out_.target_phi_residual_deg;
    double eta = lo + 0.3 * span, previous = std::nan("");
    for (int round = 0; round < 4 && !xs.empty(); ++round) {
      eta = solve_increasing(xs, ys, xs.size() < 4, target, lo, hi, xs.back(), out_.phi0_of_eta);
      // Done when an evaluated point hits the target and the surrogate agrees, or when the
      // surrogate's root stops moving: single runs scatter by more than the tolerance at small
      // N, and chasing that scatter only spends evaluations.
      std::size_t best = 0;
      for (std::size_t k = 1; k < xs.size(); ++k)
        if (std::abs(ys[k] - target) < std::abs(ys[best] - target)) best = k;
      if (std::abs(ys[best] - target) < c_.optimiser.phi0_tolerance_deg && std::abs(eta - xs[best]) < 0.02 * span) break;
      if (std::abs(eta - previous) < 0.02 * span) break;
      previous = eta;
      if (!affordable(tests.size())) break;
      run_at({eta});
    }
    if (xs.size() >= 2) {
      eta = solve_increasing(xs, ys, xs.size() < 4, target, lo, hi, eta, out_.phi0_of_eta);
    }
    note("stage 1: eta_r = " + number_text(eta) + " (" + std::to_string(xs.size()) + " DEM points)");
    return eta;
  }

  // Seed replicates at stage 1's point: the noise that the later stages' decisions are read against.
  void probe_noise() {
    std::vector<EvalRequest> batch;
    const auto cal = c_.calibration_tests();
    for (int s = 0; s <= c_.fidelity.uncertainty_seeds && c_.fidelity.uncertainty_seeds > 0; ++s)
      for (std::size_t t : cal) batch.push_back(shear(t, {eta_, 0.0, phi_c_}, "noise", c_.sample.seed + s));
    if (batch.empty()) return;
    probe_requests_ = batch;
    out_.noise_runs = evaluate(batch);
    out_.noise = noise_of(out_.noise_runs, batch);
    // The replicates are φ0 data at ηr too, and far better than stage 1's single runs: they join
    // its surrogate, and the root is solved again.
    std::map<std::uint64_t, std::vector<double>> errors_by_seed;
    for (std::size_t k = 0; k < batch.size(); ++k) {
      const std::size_t t = static_cast<std::size_t>(batch[k].test - c_.tests.data());
      if (!stage1_test(t) || !out_.noise_runs[k].ok) continue;
      errors_by_seed[batch[k].seed].push_back(sim_metrics(out_.noise_runs[k], c_.tests[t], c_).phi_residual_deg -
                                              lab_[t].phi_residual_deg);
    }
    const bool run_before = std::find(out_.eta_points.begin(), out_.eta_points.end(), eta_) != out_.eta_points.end();
    for (const auto& [seed, e] : errors_by_seed) {
      if (seed == c_.sample.seed && run_before) continue;  // that run is a stage-1 point already
      out_.eta_points.push_back(eta_);
      out_.phi0_points.push_back(out_.target_phi_residual_deg + mean(e));
    }
    if (out_.eta_points.size() >= 2) {
      const std::vector<double>& xs = out_.eta_points;
      std::set<double> distinct(xs.begin(), xs.end());
      const double eta = solve_increasing(xs, out_.phi0_points, distinct.size() < 4, out_.target_phi_residual_deg,
                                           c_.eta_r.lo, c_.eta_r.hi, eta_, out_.phi0_of_eta);
      note("stage 1 with the replicates: eta_r " + number_text(eta_) + " -> " + number_text(eta) + " (" + std::to_string(xs.size()) +
           " points)");
      eta_ = eta;
    }
    note("seed noise at stage 1's point (" + std::to_string(out_.noise.dof) + " degrees of freedom): phi_0 +-" +
         number_text(out_.noise.phi_residual_deg) + " deg, phi_p +-" + number_text(out_.noise.phi_peak_deg) + " deg, n0 +-" +
         number_text(out_.noise.n0));
  }
  Noise noise_of(const std::vector<EvalResult>& runs, const std::vector<EvalRequest>& reqs) const {
    // One replicate set per (test, parameters): the seeds are the replicates.
    std::map<std::string, std::vector<std::size_t>> sets;
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const Params& p = reqs[k].params;
      sets[reqs[k].test->name + "|" + number_text(p.eta_r) + "|" + number_text(p.knob) + "|" + number_text(p.phi_c_deg)].push_back(k);
    }
    std::vector<std::vector<double>> f0, fp, obj, n0;
    for (const auto& [key, ks] : sets) {
      f0.emplace_back(), fp.emplace_back(), obj.emplace_back(), n0.emplace_back();
      for (std::size_t k : ks) {
        if (!runs[k].ok) continue;
        const SimMetrics m = sim_metrics(runs[k], *reqs[k].test, c_);
        f0.back().push_back(m.phi_residual_deg);
        fp.back().push_back(m.phi_peak_deg);
        obj.back().push_back(residuals(runs[k], *reqs[k].test, c_).objective);
        n0.back().push_back(runs[k].n0);
      }
    }
    Noise n;
    n.phi_residual_deg = pooled_sd(f0, &n.dof);
    n.phi_peak_deg = pooled_sd(fp);
    n.objective = pooled_sd(obj);
    n.n0 = pooled_sd(n0);
    return n;
  }

  // --- the densities each group can reach, and its knob --------------------------------------------
  void scan_densities() {
    std::vector<EvalRequest> batch;
    std::vector<std::pair<std::size_t, std::size_t>> span;  // (first, count) per group
    for (std::size_t g = 0; g < c_.groups.size(); ++g) {
      const std::vector<EvalRequest> s =
          reachable_scan(c_, c_.groups[g], c_.tests[reference_test(g)], params(0), c_.sample.seed);
      span.emplace_back(batch.size(), s.size());
      batch.insert(batch.end(), s.begin(), s.end());
    }
    const std::vector<EvalResult> res = evaluate(batch);
    for (std::size_t g = 0; g < c_.groups.size(); ++g) {
      const auto [first, count] = span[g];
      GroupFit& gf = out_.groups[g];
      gf.reachable = summarise_scan({batch.begin() + first, batch.begin() + first + count},
                                    {res.begin() + first, res.begin() + first + count}, phi_c_);
      gf.knob = knob_for_group(c_, c_.groups[g], gf.reachable);
      gf.n0_target = density_target_n0(c_, c_.groups[g], gf.reachable);
      gf.reach_problem = reachability_problem(c_, c_.groups[g], gf.reachable, gf.n0_target);
      const bool movable = gf.knob.hi > gf.knob.lo;
      // A porosity measured on the same kind of model (the YADE twins) is data: the group is
      // prepared to it. A laboratory density does not transfer exactly, so a group with
      // calibration tests then fits its preparation to their response (§4.1 step 2).
      gf.from_density = movable && c_.density_measure == DensityMeasure::kPorosity && std::isfinite(gf.n0_target) &&
                        c_.groups[g].has_calibration_tests;
      gf.fitted = movable && c_.groups[g].has_calibration_tests && !gf.from_density;
      // Start from the knob that reaches the group's density when it has one: far closer than k = 0
      // for a dense or a very loose group.
      knob_[g] = std::isfinite(gf.n0_target) ? knob_for_n0(gf.knob, gf.reachable, gf.n0_target)
                                             : std::clamp(0.0, gf.knob.lo, gf.knob.hi);
      std::string msg = "group " + gf.name + ": n0 reachable " + number_text(gf.reachable.n_min) + " to " +
                        number_text(gf.reachable.n_max) + " at " + number_text(gf.reachable.Pc_kPa) + " kPa";
      if (gf.reachable.collapse)
        msg += "; beyond sigma_A " + number_text(gf.reachable.sigmaA_at_n_max_kPa) + " kPa the sample collapses at the release (n0 " +
               number_text(gf.reachable.n_at_largest_sigmaA) + "), so the knob stops there";
      if (std::isfinite(gf.n0_target))
        msg += "; target n0 " + number_text(gf.n0_target) + " (" + density_measure_name(c_.density_measure) + "), start k " +
               number_text(knob_[g]);
      note(msg);
      if (!gf.reach_problem.empty()) note("group " + gf.name + ": " + gf.reach_problem);
    }
    // Groups prepared to their porosity: compaction-only runs find the knob now; stage 3 keeps
    // them there while φc moves.
    std::vector<std::size_t> gs;
    std::vector<double> target, start;
    for (std::size_t g = 0; g < c_.groups.size(); ++g)
      if (out_.groups[g].from_density) gs.push_back(g), target.push_back(out_.groups[g].n0_target), start.push_back(knob_[g]);
    if (gs.empty()) return;
    const std::vector<double> k = hold_density(gs, target, start, std::vector<double>(gs.size(), phi_c_), "density_n0");
    for (std::size_t i = 0; i < gs.size(); ++i) {
      knob_[gs[i]] = k[i];
      held_n0_[gs[i]] = target[i];
      note("group " + out_.groups[gs[i]].name + ": prepared to its n0 " + number_text(target[i]) + ", k " + number_text(k[i]));
    }
  }
  // dn0/dk of the scan near k (its two neighbours on the rising branch), at least 0.01.
  double scan_slope(std::size_t g, double k) const {
    const GroupFit& gf = out_.groups[g];
    std::vector<double> ks, ns;
    for (const ReachablePoint& p : gf.reachable.points)
      if (p.ok && p.sigmaA_kPa <= gf.knob.sigmaA_max_kPa * (1 + 1e-9))
        ks.push_back(knob_of_point(gf.knob, p, gf.reachable.phi_c_deg)), ns.push_back(p.n0);
    double best = 0.05;
    double d_best = 1e300;
    for (std::size_t a = 0; a < ks.size(); ++a)
      for (std::size_t b = 0; b < ks.size(); ++b) {
        if (!(ks[b] > ks[a])) continue;
        const double d = std::abs(0.5 * (ks[a] + ks[b]) - k) + (ks[b] - ks[a]);
        if (d < d_best) d_best = d, best = (ns[b] - ns[a]) / (ks[b] - ks[a]);
      }
    return std::max(best, 0.01);
  }

  // Knobs that hold group gs[i] at target[i] when φc is phi_c[i]: compaction-only runs, a
  // Newton step from the scan's slope, then a secant step; the least-squares line through the
  // runs gives the knob. Returns the knobs; n0_at_start receives n0 at the starting knobs.
  std::vector<double> hold_density(const std::vector<std::size_t>& gs, const std::vector<double>& target,
                                   const std::vector<double>& start, const std::vector<double>& phi_c,
                                   const std::string& stage, std::vector<double>* n0_at_start = nullptr) {
    const double tol = 0.002;  // half the seed scatter of n0 at 2,000 spheres
    std::vector<std::vector<double>> ks(gs.size()), ns(gs.size());
    std::vector<double> k_now = start;
    std::vector<bool> done(gs.size(), false);
    for (int round = 0; round < 3; ++round) {
      std::vector<EvalRequest> batch;
      std::vector<std::size_t> which;
      for (std::size_t i = 0; i < gs.size(); ++i) {
        if (done[i]) continue;
        batch.push_back(compaction(gs[i], {eta_, k_now[i], phi_c[i]}, stage));
        which.push_back(i);
      }
      if (batch.empty()) break;
      const std::vector<EvalResult> res = evaluate(batch);
      for (std::size_t j = 0; j < which.size(); ++j) {
        const std::size_t i = which[j];
        const DensityKnob& knob = out_.groups[gs[i]].knob;
        if (!res[j].ok) {
          done[i] = true;
          continue;
        }
        ks[i].push_back(k_now[i]);
        ns[i].push_back(res[j].n0);
        if (round == 0 && n0_at_start) (*n0_at_start)[i] = res[j].n0;
        if (std::abs(res[j].n0 - target[i]) < tol) {
          done[i] = true;
          continue;
        }
        double slope = scan_slope(gs[i], k_now[i]);
        if (ks[i].size() >= 2) {
          const Line l = fit_line(ks[i], ns[i]);
          if (l.b > 0) slope = l.b;
        }
        const double k_next = std::clamp(k_now[i] + (target[i] - res[j].n0) / slope, knob.lo, knob.hi);
        if (std::abs(k_next - k_now[i]) < 1e-3) done[i] = true;  // at a bound, or no move left
        k_now[i] = k_next;
      }
    }
    std::vector<double> out(gs.size());
    for (std::size_t i = 0; i < gs.size(); ++i) {
      const DensityKnob& knob = out_.groups[gs[i]].knob;
      if (ks[i].empty()) {
        out[i] = start[i];
        continue;
      }
      // The run closest to the target, unless the line through the runs says otherwise.
      std::size_t best = 0;
      for (std::size_t k = 1; k < ks[i].size(); ++k)
        if (std::abs(ns[i][k] - target[i]) < std::abs(ns[i][best] - target[i])) best = k;
      out[i] = ks[i][best];
      const Line l = fit_line(ks[i], ns[i]);
      if (ks[i].size() >= 2 && l.b > 0) out[i] = std::clamp((target[i] - l.a) / l.b, knob.lo, knob.hi);
    }
    return out;
  }

  // --- stage 2: each group's knob from its own tests --------------------------------------------------
  void stage_density(double span) {
    struct Stage {
      std::size_t g;
      std::vector<double> xs, ys, n0s;
    };
    std::vector<Stage> stages;
    for (std::size_t g = 0; g < c_.groups.size(); ++g)
      if (out_.groups[g].fitted) stages.push_back({g, {}, {}, {}});
    if (stages.empty()) return;
    std::vector<EvalRequest> batch;
    std::vector<std::pair<std::size_t, double>> points;  // (stage, k) per block of requests
    auto add_point = [&](std::size_t s, double k) {
      for (std::size_t t : calibration_tests_of(stages[s].g)) batch.push_back(shear(t, params(k), "density", c_.sample.seed));
      points.emplace_back(s, k);
    };
    auto collect = [&] {
      const std::vector<EvalResult> res = evaluate(batch);
      std::size_t at = 0;
      for (const auto& [s, k] : points) {
        const std::vector<std::size_t> tests = calibration_tests_of(stages[s].g);
        std::vector<double> obj;
        double n0 = std::nan("");
        for (std::size_t i = 0; i < tests.size(); ++i) {
          const EvalResult& r = res[at + i];
          obj.push_back(residuals(r, c_.tests[tests[i]], c_).objective);
          if (tests[i] == reference_test(stages[s].g) && r.ok) n0 = r.n0;
          record_phi0(tests[i], r);
        }
        at += tests.size();
        double j = 0;
        for (double o : obj) j += o / obj.size();
        if (!std::isfinite(j)) continue;  // a failed run leaves the point out
        stages[s].xs.push_back(k);
        stages[s].ys.push_back(j);
        stages[s].n0s.push_back(n0);
      }
      batch.clear();
      points.clear();
    };
    for (std::size_t s = 0; s < stages.size(); ++s) {
      GroupFit& gf = out_.groups[stages[s].g];
      const double centre = knob_[stages[s].g];
      std::set<double> seen;
      gf.bracket_lo = std::max(gf.knob.lo, centre - span);
      gf.bracket_hi = std::min(gf.knob.hi, centre + span);
      for (double x : {centre - span, centre, centre + span}) {
        x = std::clamp(x, gf.knob.lo, gf.knob.hi);
        if (seen.insert(x).second) add_point(s, x);
      }
    }
    if (!affordable(batch.size())) return;
    collect();
    // One refinement: each group's surrogate minimum, unless a run is already within tolerance of it.
    const double tol = c_.optimiser.knob_tolerance;
    for (std::size_t s = 0; s < stages.size(); ++s) {
      if (stages[s].xs.size() < 2) continue;
      const GroupFit& gf = out_.groups[stages[s].g];
      const Quadratic q = fit_quadratic(stages[s].xs, stages[s].ys);
      const double x_new = q.c > 0 ? minimise_bounded(q, gf.knob.lo, gf.knob.hi, knob_[stages[s].g])
                                   : stages[s].xs[std::min_element(stages[s].ys.begin(), stages[s].ys.end()) - stages[s].ys.begin()];
      const bool known = std::any_of(stages[s].xs.begin(), stages[s].xs.end(), [&](double x) { return std::abs(x - x_new) < tol; });
      if (!known) add_point(s, x_new);
    }
    if (!batch.empty() && affordable(batch.size())) collect();
    batch.clear();
    points.clear();
    for (Stage& st : stages) {
      GroupFit& gf = out_.groups[st.g];
      if (st.xs.empty()) continue;
      // The surrogate's minimum over all the stage's points, not the luckiest single run: a
      // minimum over noisy values is biased towards noise.
      const Quadratic q = fit_quadratic(st.xs, st.ys);
      const std::size_t k = std::min_element(st.ys.begin(), st.ys.end()) - st.ys.begin();
      double x_best = st.xs[k];
      if (st.xs.size() >= 3 && q.c > 0) x_best = minimise_bounded(q, gf.knob.lo, gf.knob.hi, x_best);
      knob_[st.g] = x_best;
      gf.misfit_of_k = q;
      gf.stage_k = st.xs;
      gf.stage_misfit = st.ys;
      // The density this group is now held at: the line n0(k) through the stage's runs.
      const Line l = fit_line(st.xs, st.n0s);
      held_n0_[st.g] = std::isfinite(l.b) && l.b > 0 ? l(x_best) : st.n0s[k];
      note("stage density, group " + gf.name + ": k " + number_text(x_best) + " (surrogate misfit " + number_text(q(x_best)) +
           ", best run " + number_text(st.ys[k]) + ", " + std::to_string(st.xs.size()) + " DEM points; holds n0 " +
           number_text(held_n0_[st.g]) + ")");
    }
  }

  // --- stage 3: φc from the peaks of every group, densities held --------------------------------------
  void stage_phi_c(double span) {
    std::vector<std::size_t> gs, peak_tests;
    for (std::size_t g = 0; g < c_.groups.size(); ++g)
      if (c_.groups[g].has_calibration_tests) gs.push_back(g);
    for (std::size_t t : c_.calibration_tests())
      if (c_.tests[t].drained()) peak_tests.push_back(t);
    if (gs.empty() || peak_tests.empty()) return;
    const double centre = phi_c_;
    std::vector<double> phis;
    for (double x : {centre - span, centre, centre + span}) {
      x = std::clamp(x, c_.phi_c_deg.lo, c_.phi_c_deg.hi);
      if (std::find(phis.begin(), phis.end(), x) == phis.end()) phis.push_back(x);
    }
    bracket_phi_ = {phis.front(), phis.back()};
    std::map<double, std::vector<double>> knobs_at;  // φc → knob per group (in gs order)
    std::vector<double> held, start;
    for (std::size_t g : gs) {
      start.push_back(knob_[g]);
      held.push_back(held_n0_.count(g) ? held_n0_[g] : std::nan(""));
    }
    std::map<double, std::vector<double>> n0_fixed_k;  // φc → n0 at the unchanged knobs
    // The knobs at each new φc: every (φc, group) re-solve in the same compaction batches.
    auto solve_knobs = [&](const std::vector<double>& phi_list) {
      std::vector<std::size_t> jobs_g;
      std::vector<double> jobs_phi, target, from;
      std::vector<std::pair<double, std::size_t>> where;  // (φc, index in gs)
      for (double phi : phi_list) {
        knobs_at[phi] = start;
        n0_fixed_k[phi].assign(gs.size(), std::nan(""));
        if (phi == centre) continue;
        // Groups with a density to hold are re-solved; a group with a fixed knob keeps it.
        for (std::size_t i = 0; i < gs.size(); ++i)
          if ((out_.groups[gs[i]].fitted || out_.groups[gs[i]].from_density) && std::isfinite(held[i])) {
            jobs_g.push_back(gs[i]), jobs_phi.push_back(phi), target.push_back(held[i]), from.push_back(start[i]);
            where.emplace_back(phi, i);
          }
      }
      std::vector<double> n0s(jobs_g.size(), std::nan(""));
      const std::vector<double> solved = hold_density(jobs_g, target, from, jobs_phi, "phi_c_density", &n0s);
      for (std::size_t j = 0; j < jobs_g.size(); ++j) {
        knobs_at[where[j].first][where[j].second] = solved[j];
        n0_fixed_k[where[j].first][where[j].second] = n0s[j];
      }
    };
    std::vector<std::vector<double>> x(peak_tests.size()), err(peak_tests.size());
    auto shear_at = [&](const std::vector<double>& phi_list) {
      solve_knobs(phi_list);
      std::vector<EvalRequest> batch;
      for (double phi : phi_list)
        for (std::size_t t : peak_tests) {
          const std::size_t i = std::find(gs.begin(), gs.end(), c_.tests[t].group) - gs.begin();
          batch.push_back(shear(t, {eta_, knobs_at[phi][i], phi}, "phi_c", c_.sample.seed));
        }
      if (!affordable(batch.size())) return false;
      const std::vector<EvalResult> res = evaluate(batch);
      std::size_t at = 0;
      for (double phi : phi_list)
        for (std::size_t i = 0; i < peak_tests.size(); ++i, ++at) {
          record_phi0(peak_tests[i], res[at]);
          if (!res[at].ok) continue;
          x[i].push_back(phi);
          err[i].push_back(sim_metrics(res[at], c_.tests[peak_tests[i]], c_).phi_peak_deg - lab_[peak_tests[i]].phi_peak_deg);
          phi0_vs_phi_c_.emplace_back(phi, sim_metrics(res[at], c_.tests[peak_tests[i]], c_).phi_residual_deg);
        }
      return true;
    };
    if (!shear_at(phis)) return;
    PeakModel model = fit_peak_model(peak_tests, x, err, centre);
    const bool noise_known = std::isfinite(out_.noise.phi_peak_deg);
    const double sigma = noise_known ? out_.noise.phi_peak_deg : 0.7;
    const int noise_dof = noise_known ? out_.noise.dof : 0;
    auto determined = [&](const PeakModel& m) {
      return m.chi2(sigma) > slope_threshold(static_cast<int>(m.lines.size()), noise_dof);
    };
    double phi_new = centre;
    phi_c_held_ = !determined(model);
    held_noise_ = {sigma, noise_dof};
    if (phi_c_held_) {
      note("stage phi_c: the peaks do not move with phi_c beyond the seed noise (chi2 " + number_text(model.chi2(sigma)) +
           " < " + number_text(slope_threshold(static_cast<int>(model.lines.size()), noise_dof)) + "); phi_c stays at " + number_text(centre) + " deg");
    } else {
      phi_new = std::clamp(model.best_phi_c(), std::max(c_.phi_c_deg.lo, centre - 2 * span),
                           std::min(c_.phi_c_deg.hi, centre + 2 * span));
      const bool known = std::any_of(phis.begin(), phis.end(), [&](double p) { return std::abs(p - phi_new) < c_.optimiser.phi_c_tolerance_deg; });
      if (!known && shear_at({phi_new})) {
        model = fit_peak_model(peak_tests, x, err, centre);
        phi_new = std::clamp(model.best_phi_c(), std::max(c_.phi_c_deg.lo, centre - 2 * span),
                             std::min(c_.phi_c_deg.hi, centre + 2 * span));
        bracket_phi_ = {std::min(bracket_phi_[0], phi_new), std::max(bracket_phi_[1], phi_new)};
      }
      if (!std::isfinite(phi_new)) phi_new = centre;
    }
    out_.peak_model = model;
    // The knobs at the new φc: the line k(φc) through the held-density solutions; its slope is
    // the φc–preparation correlation the report shows.
    for (std::size_t i = 0; i < gs.size(); ++i) {
      std::vector<double> ps, ks, n0s;
      for (const auto& [phi, k] : knobs_at) ps.push_back(phi), ks.push_back(k[i]);
      const Line l = fit_line(ps, ks);
      GroupFit& gf = out_.groups[gs[i]];
      if ((gf.fitted || gf.from_density) && std::isfinite(l.b)) {
        gf.dk_dphi_c = l.b;
        knob_[gs[i]] = std::clamp(l(phi_new), gf.knob.lo, gf.knob.hi);
      }
      std::vector<double> pn, nn;
      for (const auto& [phi, row] : n0_fixed_k)
        if (std::isfinite(row[i])) pn.push_back(phi), nn.push_back(row[i]);
      if (std::isfinite(held[i])) pn.push_back(centre), nn.push_back(held[i]);
      const Line ln = fit_line(pn, nn);
      if (std::isfinite(ln.b)) gf.dn0_dphi_c = ln.b;
    }
    note("stage phi_c: " + number_text(phi_new) + " deg (peak model over " + std::to_string(model.lines.size()) +
         " tests, sensitivity " + number_text(model.sensitivity()) + " deg of phi_p per deg)");
    phi_c_ = phi_new;
  }

  // φ0 should not depend on density or φc (> 15°), but a finite sample and a test that ends short
  // of the critical state leave some; one secant step on ηr (stage 1's slope) keeps the residual
  // angle on target while stages 2-3 move. Every run of the pass shares ηr, so their φ0 errors are
  // replicates: their mean is far less noisy than any single run.
  bool correct_eta_drift() {
    if (phi0_errors_.empty()) return false;
    const double drift = mean(phi0_errors_);
    const double n = static_cast<double>(phi0_errors_.size());
    double var = 0;
    for (double e : phi0_errors_) var += (e - drift) * (e - drift);
    // The drift counts when it is significant: twice its standard error, from the runs' own
    // spread or the seed noise of one run, whichever is larger.
    double se = n > 1 ? std::sqrt(var / (n - 1) / n) : 0;
    if (std::isfinite(out_.noise.phi_residual_deg)) se = std::max(se, out_.noise.phi_residual_deg / std::sqrt(n));
    const double slope = out_.phi0_of_eta.slope(eta_);
    if (!(slope > 0) || !(se > 0) || std::abs(drift) <= 2 * se) return false;
    const double eta = std::clamp(eta_ - drift / slope, c_.eta_r.lo, c_.eta_r.hi);
    note("phi_0 over this pass is off by " + number_text(drift) + " deg on average (" + std::to_string(phi0_errors_.size()) +
         " runs): eta_r " + number_text(eta_) + " -> " + number_text(eta));
    eta_ = eta;
    return true;
  }

  // --- groups without calibration tests: prepared to their density, then predicted ----------------
  void predict_groups() {
    std::vector<std::size_t> gs;
    std::vector<double> target, start;
    for (std::size_t g = 0; g < c_.groups.size(); ++g) {
      GroupFit& gf = out_.groups[g];
      if (c_.groups[g].has_calibration_tests || gf.knob.hi <= gf.knob.lo) continue;
      if (!std::isfinite(gf.n0_target)) {
        note("group " + gf.name + " has no calibration test and no density (n0 or Dr): prepared by plain compaction");
        continue;
      }
      gs.push_back(g);
      target.push_back(gf.n0_target);
      start.push_back(knob_for_n0(gf.knob, gf.reachable, gf.n0_target));
    }
    if (gs.empty()) return;
    const std::vector<double> k =
        hold_density(gs, target, start, std::vector<double>(gs.size(), phi_c_), "predict_density");
    for (std::size_t i = 0; i < gs.size(); ++i) {
      knob_[gs[i]] = k[i];
      note("group " + out_.groups[gs[i]].name + ": prepared to its density, k " + number_text(k[i]));
    }
  }

  // --- the fitted parameters on every test, more seeds on the calibration tests ------------------------
  void final_runs() {
    std::vector<EvalRequest> batch;
    for (std::size_t g = 0; g < c_.groups.size(); ++g) {
      GroupFit& gf = out_.groups[g];
      gf.k = knob_[g];
      gf.preparation = knob_to_preparation(gf.knob, params(gf.k));
    }
    for (std::size_t t = 0; t < c_.tests.size(); ++t)
      batch.push_back(shear(t, params(knob_[c_.tests[t].group]), c_.tests[t].calibration() ? "final" : "validation",
                            c_.sample.seed));
    const auto cal = c_.calibration_tests();
    for (int s = 1; s <= c_.fidelity.uncertainty_seeds; ++s)
      for (std::size_t t : cal) batch.push_back(shear(t, params(knob_[c_.tests[t].group]), "uncertainty", c_.sample.seed + s));
    if (c_.fidelity.size_check_n_particles > 0)
      for (std::size_t t : cal) {
        EvalRequest r = shear(t, params(knob_[c_.tests[t].group]), "size_check", c_.sample.seed);
        r.n_particles = c_.fidelity.size_check_n_particles;
        batch.push_back(r);
      }
    const std::vector<EvalResult> res = evaluate(batch);
    std::size_t at = 0;
    out_.final_runs.assign(res.begin(), res.begin() + c_.tests.size());
    at = c_.tests.size();
    out_.seed_runs.assign(c_.tests.size(), {});
    for (int s = 1; s <= c_.fidelity.uncertainty_seeds; ++s)
      for (std::size_t t : cal) out_.seed_runs[t].push_back(res[at++]);
    if (c_.fidelity.size_check_n_particles > 0)
      for (std::size_t k = 0; k < cal.size(); ++k) out_.size_runs.push_back(res[at++]);
    for (std::size_t g = 0; g < c_.groups.size(); ++g) {
      const EvalResult& r = out_.final_runs[reference_test(g)];
      if (r.ok) out_.groups[g].n0_fitted = r.n0;
    }
    // Noise for the report: the final replicates pooled with the early probe.
    std::vector<EvalResult> runs = out_.noise_runs;
    std::vector<EvalRequest> reqs = probe_requests_;
    for (std::size_t t : cal) {
      runs.push_back(out_.final_runs[t]);
      reqs.push_back(shear(t, params(knob_[c_.tests[t].group]), "final", c_.sample.seed));
      for (const EvalResult& r : out_.seed_runs[t]) {
        runs.push_back(r);
        reqs.push_back(reqs.back());
      }
    }
    out_.noise = noise_of(runs, reqs);
  }

  // --- what the tests determine -------------------------------------------------------------------------
  void assess() {
    const Noise& n = out_.noise;
    {
      std::vector<double> ps, f0;
      for (const auto& [p, f] : phi0_vs_phi_c_) ps.push_back(p), f0.push_back(f);
      out_.dphi0_dphi_c = fit_line(ps, f0).b;
    }
    {
      ParameterAssessment a;
      a.name = "eta_r";
      a.value = eta_;
      a.lo = c_.eta_r.lo, a.hi = c_.eta_r.hi;
      a.sensitivity = out_.phi0_of_eta.slope(eta_);
      a.sensitivity_unit = "deg of phi_0 per unit eta_r";
      const double noise = std::hypot(std::isfinite(n.phi_residual_deg) ? n.phi_residual_deg : 0, out_.unsteady_phi_uncertainty_deg);
      a.noise = noise;
      a.noise_unit = "deg of phi_0";
      double sxx = 0;
      const double m = mean(out_.eta_points);
      for (double x : out_.eta_points) sxx += (x - m) * (x - m);
      const double se_slope = noise > 0 && sxx > 0 ? noise / std::sqrt(sxx) : std::nan("");
      // Significant at 95 %: the slope stands Student's t standard errors clear of zero. The
      // noise is the seed scatter (estimated, n.dof degrees of freedom) plus the unsteady-window
      // allowance (a stated figure, not estimated), hence Welch–Satterthwaite's degrees of freedom.
      const int dof = satterthwaite_dof(n.phi_residual_deg, n.dof, noise);
      a.determined = std::isfinite(a.sensitivity) && std::isfinite(se_slope) &&
                     std::abs(a.sensitivity) >= t_threshold(dof) * se_slope;
      if (std::isfinite(a.sensitivity) && a.sensitivity != 0) a.sigma = noise / std::abs(a.sensitivity);
      a.note = a.determined ? "set by the residual angles of the stage-1 tests"
                            : "not determined: phi_0 does not change beyond the seed noise over the points run";
      if (out_.unsteady_phi_uncertainty_deg > 0)
        a.note += "; no residual window was steady, so +-" + number_text(out_.unsteady_phi_uncertainty_deg) +
                  " deg of phi_0 is added to the noise (a test run to the critical state would remove it)";
      double blo = 1e300, bhi = -1e300;
      for (double x : out_.eta_points) blo = std::min(blo, x), bhi = std::max(bhi, x);
      flag_edges(a, blo, bhi);
      out_.parameters.push_back(a);
    }
    {
      ParameterAssessment a;
      a.name = "phi_c_deg";
      a.value = phi_c_;
      a.lo = c_.phi_c_deg.lo, a.hi = c_.phi_c_deg.hi;
      const PeakModel& pm = out_.peak_model;
      a.sensitivity = pm.sensitivity();
      a.sensitivity_unit = "deg of phi_p per deg of phi_c (sqrt of the sum of squares over tests)";
      a.noise = n.phi_peak_deg;
      a.noise_unit = "deg of phi_p";
      const int m = static_cast<int>(pm.lines.size());
      a.determined = m > 0 && std::isfinite(n.phi_peak_deg) && pm.chi2(n.phi_peak_deg) > slope_threshold(m, n.dof);
      if (a.sensitivity > 0) a.sigma = n.phi_peak_deg / a.sensitivity;
      if (a.determined && phi_c_held_) {
        // The final replicates find the peaks sensitive, but the stage, on stage 1's noise
        // estimate, did not fit φc: the value is where the runs started, so it is not reported
        // as determined.
        a.determined = false;
        a.note = "not fitted: the phi_c stage found the peaks not moving beyond stage 1's seed noise (+-" +
                 number_text(held_noise_.first) + " deg of phi_p at " + std::to_string(held_noise_.second) +
                 " degrees of freedom) and kept the start value " + number_text(phi_c_) +
                 " deg, while the final replicates (+-" + number_text(n.phi_peak_deg) + " deg, " +
                 std::to_string(n.dof) + " dof) find them sensitive (chi2 " + number_text(pm.chi2(n.phi_peak_deg)) +
                 " > " + number_text(slope_threshold(m, n.dof)) + "); the peak model's best phi_c is " +
                 number_text(pm.best_phi_c()) + " deg. More samples per point (fidelity.seeds_per_point) settle it";
      } else if (a.determined) {
        a.note = "set by the peaks of " + std::to_string(m) + " drained calibration tests";
      } else {
        a.note = m == 0 ? "not determined: no drained calibration test"
                        : "not determined by these tests: over phi_c " + number_text(a.lo) + "-" + number_text(a.hi) +
                              " deg the peaks would move by about " + number_text(a.sensitivity * (a.hi - a.lo)) +
                              " deg against a seed noise of +-" + number_text(n.phi_peak_deg) +
                              " deg (chi2 " + number_text(pm.chi2(n.phi_peak_deg)) + " <= " + number_text(slope_threshold(m, n.dof)) + ", the 95 % level of an F test with " +
                              std::to_string(n.dof) + " noise degrees of freedom" +
                              "); the runs used " + number_text(phi_c_) +
                              " deg. Add a dense (dilatant) test: its peak depends on phi_c";
      }
      flag_edges(a, bracket_phi_[0], bracket_phi_[1]);
      out_.parameters.push_back(a);
    }
    for (std::size_t g = 0; g < c_.groups.size(); ++g) {
      const GroupFit& gf = out_.groups[g];
      ParameterAssessment a;
      a.name = "knob[" + gf.name + "]";
      a.value = gf.k;
      a.lo = gf.knob.lo, a.hi = gf.knob.hi;
      if (!gf.fitted) {
        a.determined = std::isfinite(gf.n0_target);
        if (a.determined) {
          // The knob is known to within the n0 noise over the local dn0/dk.
          a.sensitivity = scan_slope(g, gf.k);
          a.sensitivity_unit = "dn0/dk of the reachable-density scan";
          a.noise = n.n0;
          a.noise_unit = "n0";
          if (std::isfinite(n.n0)) a.sigma = n.n0 / a.sensitivity;
        }
        a.note = gf.knob.hi <= gf.knob.lo ? "fixed by its preparation kind"
                 : gf.from_density ? "set by the group's porosity n0 " + number_text(gf.n0_target) + " (compaction only)"
                 : a.determined ? "no calibration test: set by the group's density (" +
                                      std::string(density_measure_name(c_.density_measure)) + "), its tests predicted"
                                : "no calibration test and no density: plain compaction";
        flag_edges(a, std::nan(""), std::nan(""));
        if (!gf.reach_problem.empty()) a.note += "; " + gf.reach_problem;
        out_.parameters.push_back(a);
        continue;
      }
      const std::size_t m = calibration_tests_of(g).size();
      const double noise = n.objective / std::sqrt(static_cast<double>(std::max<std::size_t>(1, m)));
      a.noise = noise;
      a.noise_unit = "misfit (mean over the group's calibration tests)";
      a.sensitivity = 2 * gf.misfit_of_k.c;
      a.sensitivity_unit = "curvature of the misfit, d2J/dk2";
      double lo_j = 1e300, hi_j = -1e300;
      for (double k : gf.stage_k) lo_j = std::min(lo_j, gf.misfit_of_k(k)), hi_j = std::max(hi_j, gf.misfit_of_k(k));
      a.determined = gf.misfit_of_k.c > 0 && std::isfinite(noise) && hi_j - lo_j > 2 * noise;
      if (gf.misfit_of_k.c > 0) a.sigma = std::sqrt(noise / gf.misfit_of_k.c);
      a.note = a.determined ? "set by the misfit of the group's calibration tests"
                            : "not determined: the misfit changes less than twice its seed noise over the points run";
      flag_edges(a, gf.bracket_lo, gf.bracket_hi);
      if (!gf.reach_problem.empty()) a.note += "; " + gf.reach_problem;
      out_.parameters.push_back(a);
    }
  }

  const CalibrationConfig& c_;
  Evaluator& e_;
  CalibrationResult out_;
  std::vector<LabMetrics> lab_;
  double eta_ = 0, phi_c_ = 30;
  std::vector<double> knob_;
  std::map<std::size_t, double> held_n0_;
  std::array<double, 2> bracket_phi_{std::nan(""), std::nan("")};
  // The last φc stage declined to move φc (its peaks did not move beyond the noise measured at
  // stage 1's point): φc is then its start value, not a fit, whatever the final noise says.
  bool phi_c_held_ = false;
  std::pair<double, int> held_noise_{std::nan(""), 0};  // that stage's φp noise (deg) and its dof
  std::vector<double> phi0_errors_;
  std::vector<std::pair<double, double>> phi0_vs_phi_c_;
  std::vector<EvalRequest> probe_requests_;
  int reserve_ = 0;
  std::set<std::string> shear_keys_, prep_keys_;
  std::vector<std::string> log_;
  bool exhausted_ = false;
};

}  // namespace

Result<CalibrationResult> run_calibration(const CalibrationConfig& config, Evaluator& evaluator) {
  Procedure p(config, evaluator);
  CalibrationResult r = p.run();
  for (std::size_t t = 0; t < config.tests.size(); ++t)
    if (config.tests[t].calibration() && !r.final_runs[t].ok)
      return Status::Error(ErrorCode::kNotConverged,
                           "the fitted parameters failed to run on " + config.tests[t].name + ": " + r.final_runs[t].error);
  return r;
}

}  // namespace grainfit::calibrate
