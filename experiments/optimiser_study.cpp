// optimiser_study: "optimisers: where methods fail" (issue 6). On the calibration problem of a
// sand.json, local derivative-free methods (NLopt Nelder-Mead, BOBYQA, COBYLA) minimise the raw
// DEM misfit of metrics.hpp directly over (ηr, knob, φc), one DEM run per evaluation; the staged,
// surrogate-based procedure of `calibrate` (stages.hpp) runs on the same problem. The chosen
// point of every method is run again with two other sample seeds: the raw objective is noisy,
// so the lowest raw value found is partly luck, and the re-run shows how much.
//
// Writes <out>/evaluations.csv (every evaluation), <out>/summary.csv and <out>/summary.md.
// Evaluations are cached on disk by the library's Evaluator, so a rerun costs nothing.
// Exit status: 0 done, 1 a method produced no finished DEM run or an output could not be
// written, 2 bad input.
#include <CLI/CLI.hpp>
#include <nlopt.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "grainfit/calibrate/config.hpp"
#include "grainfit/calibrate/evaluator.hpp"
#include "grainfit/calibrate/mpi_pool.hpp"
#include "grainfit/calibrate/metrics.hpp"
#include "grainfit/calibrate/stages.hpp"

using namespace grainfit;
using namespace grainfit::calibrate;
namespace fs = std::filesystem;

namespace {

// metrics.hpp gives a failed DEM run (divergence, no equilibrium) an infinite misfit. BOBYQA and
// COBYLA build models through the values they see and cannot take infinity, so the optimisers
// see this finite value instead: far above the misfit of any run that finishes (about 0.1-3).
constexpr double kFailedObjective = 10.0;
// Re-evaluation with seeds seed+1 and seed+2 (2 and 3 for the usual seed 1): the same seeds as
// calibrate's uncertainty runs when uncertainty_seeds is 2, so those are shared cache entries.
constexpr int kReevalSeeds = 2;

struct Options {
  std::string config = "experiments/scenes/optimiser_twin.json";
  std::string out = "experiments/results/optimisers";
  std::string cache = "out/optimiser_study/evaluations";
  int budget = 40;
  int parallel = 1;
  std::vector<std::string> methods{"calibrate", "table2", "neldermead", "bobyqa", "cobyla"};
};

const std::vector<std::pair<std::string, nlopt_algorithm>>& local_methods() {
  static const std::vector<std::pair<std::string, nlopt_algorithm>> m{
      {"neldermead", NLOPT_LN_NELDERMEAD}, {"bobyqa", NLOPT_LN_BOBYQA}, {"cobyla", NLOPT_LN_COBYLA}};
  return m;
}

std::optional<nlopt_algorithm> algorithm_of(const std::string& name) {
  for (const auto& [n, a] : local_methods())
    if (n == name) return a;
  return std::nullopt;
}

// The fitted parameters mapped onto the unit cube, so that one initial step and one tolerance
// mean the same for ηr in [0, 1], the knob in [-1, 1] and φc in degrees.
struct UnitBox {
  Bounds eta_r, knob{-1, 1}, phi_c;
  static double to_range(double u, Bounds b) { return b.lo + u * (b.hi - b.lo); }
  Params params(const double* u) const {
    Params p;
    p.eta_r = to_range(u[0], eta_r);
    p.knob = to_range(u[1], knob);
    p.phi_c_deg = to_range(u[2], phi_c);
    return p;
  }
};

// One evaluation as the CSV records it.
struct Evaluation {
  std::string method, role;  ///< role: "search" or "reevaluation"
  int index = 0;             ///< distinct DEM runs of the method's search so far
  bool repeat = false;       ///< the same point and seed as an earlier call of this method
  EvalResult run;
  Residuals res;
  double objective = 0;      ///< what the optimiser saw (kFailedObjective for a failed run)
};

struct MethodResult {
  std::string method;
  std::vector<Evaluation> search, reeval;
  bool found = false;        ///< at least one finished run
  Params chosen;             ///< the point the method returns
  double chosen_objective = std::nan(""), chosen_n0 = std::nan("");
  int distinct_runs = 0;
  double dem_wall_s = 0;     ///< stored wall time of its distinct search runs (cache-independent)
  std::string stop;
};

// The study compares optimisers on one test with one fixed meaning of the knob (as calibrate had
// before its reachable-density scan): σA,max = min(σA bound, 1.25·Pc).
const LabTest& calibration_test(const CalibrationConfig& c) { return c.tests[c.calibration_tests().front()]; }
DensityKnob study_knob(const CalibrationConfig& c) {
  DensityKnob k;
  k.sigmaA_max_kPa = std::min(c.sigmaA_kPa.hi, 1.25 * calibration_test(c).Pc_kPa);
  k.phi_c_comp_min_deg = c.phi_c_comp_deg.lo;
  return k;
}

double objective_of(const Residuals& r) { return std::isfinite(r.objective) ? r.objective : kFailedObjective; }

// Runs (or reads from the cache) one DEM evaluation of the calibration test and scores it.
class Scorer {
 public:
  Scorer(const CalibrationConfig& c, Evaluator& e) : c_(c), e_(e) {}
  Evaluation score(const std::string& method, const std::string& role, const Params& p, std::uint64_t seed) {
    EvalRequest r;
    r.params = p;
    r.test = &calibration_test(c_);
    r.knob = study_knob(c_);
    r.seed = seed;
    r.stage = method;
    Evaluation ev;
    ev.method = method;
    ev.role = role;
    ev.run = e_.run({r})[0];
    ev.res = residuals(ev.run, calibration_test(c_), c_);
    ev.objective = objective_of(ev.res);
    return ev;
  }
  const CalibrationConfig& config() const { return c_; }

 private:
  const CalibrationConfig& c_;
  Evaluator& e_;
};

// Numbers the method's distinct runs and adds their stored wall time: a repeated point costs
// nothing (the DEM is deterministic and the run is cached), so it is not counted again.
void account(MethodResult& m, std::set<std::string>& keys, Evaluation& ev) {
  ev.repeat = !keys.insert(ev.run.key).second;
  if (!ev.repeat) {
    ++m.distinct_runs;
    m.dem_wall_s += ev.run.wall_s;
  }
  ev.index = m.distinct_runs;
}

// The lowest raw objective over the finished search runs: the point a method that trusts raw
// values returns.
void choose_best_raw(MethodResult& m) {
  for (const Evaluation& ev : m.search) {
    if (!ev.run.ok || !std::isfinite(ev.res.objective)) continue;
    if (!m.found || ev.objective < m.chosen_objective) {
      m.found = true;
      m.chosen = ev.run.params;
      m.chosen_objective = ev.objective;
      m.chosen_n0 = ev.run.n0;
    }
  }
}

void reevaluate(Scorer& s, MethodResult& m) {
  if (!m.found) return;
  for (int k = 1; k <= kReevalSeeds; ++k) m.reeval.push_back(s.score(m.method, "reevaluation", m.chosen, s.config().sample.seed + k));
}

// --- local methods on the raw objective ------------------------------------------------------

struct SearchContext {
  Scorer* scorer;
  const UnitBox* box;
  MethodResult* result;
  std::set<std::string> keys;
  double best = std::numeric_limits<double>::infinity();
};

double raw_objective(unsigned n, const double* u, double* grad, void* data) {
  (void)n;
  (void)grad;  // derivative-free algorithms only: NLopt never asks for a gradient
  auto& ctx = *static_cast<SearchContext*>(data);
  MethodResult& m = *ctx.result;
  Evaluation ev = ctx.scorer->score(m.method, "search", ctx.box->params(u), ctx.scorer->config().sample.seed);
  account(m, ctx.keys, ev);
  ctx.best = std::min(ctx.best, ev.objective);
  std::fprintf(stderr, "optimiser_study: [%s %zu] eta_r %.4f knob %+.3f phi_c %.2f -> %.4f%s (best %.4f)\n",
               m.method.c_str(), m.search.size() + 1, ev.run.params.eta_r, ev.run.params.knob,
               ev.run.params.phi_c_deg, ev.objective, ev.run.ok ? "" : " (failed run)", ctx.best);
  m.search.push_back(std::move(ev));
  return m.search.back().objective;
}

struct NloptDeleter {
  void operator()(nlopt_opt o) const { nlopt_destroy(o); }
};

MethodResult run_local(Scorer& s, const std::string& name, nlopt_algorithm algorithm, int budget) {
  MethodResult m;
  m.method = name;
  const CalibrationConfig& c = s.config();
  const UnitBox box{c.eta_r, {-1, 1}, c.phi_c_deg};
  SearchContext ctx{&s, &box, &m, {}};
  std::unique_ptr<nlopt_opt_s, NloptDeleter> opt(nlopt_create(algorithm, 3));
  if (!opt) {
    m.stop = "NLopt could not create the optimiser";
    return m;
  }
  nlopt_set_lower_bounds1(opt.get(), 0.0);
  nlopt_set_upper_bounds1(opt.get(), 1.0);
  nlopt_set_min_objective(opt.get(), raw_objective, &ctx);
  nlopt_set_maxeval(opt.get(), budget);
  // A quarter of each range: large enough that the first moves see more than the seed noise.
  nlopt_set_initial_step1(opt.get(), 0.25);
  // 1e-3 of a range (0.001 in ηr, 0.025° in φc) is far below what the noise can resolve, so in
  // practice the budget or the method's own collapse ends the search, not this tolerance.
  nlopt_set_xtol_abs1(opt.get(), 1e-3);
  std::array<double, 3> u{0.5, 0.5, 0.5};  // the middle of the bounds
  double f = 0;
  const nlopt_result r = nlopt_optimize(opt.get(), u.data(), &f);
  m.stop = nlopt_result_to_string(r);
  choose_best_raw(m);
  return m;
}

// --- the staged calibration of `calibrate` -----------------------------------------------------

MethodResult run_staged(const CalibrationConfig& c, const std::string& cache, Scorer& s, MpiPool& pool) {
  MethodResult m;
  m.method = "calibrate";
  Evaluator ev(c, cache);  // its own evaluator, so that all() lists only the procedure's runs
  ev.set_pool(&pool);
  auto result = run_calibration(c, ev);
  std::set<std::string> keys;
  for (const EvalResult& r : ev.all()) {
    // Its uncertainty runs (seeds 2 and 3 at the fitted point) are this study's re-evaluation.
    if (r.stage == "uncertainty" || r.prepare_only) continue;
    Evaluation e;
    e.method = m.method;
    e.role = "search";
    e.run = r;
    e.res = residuals(r, calibration_test(c), c);
    e.objective = objective_of(e.res);
    account(m, keys, e);
    m.search.push_back(std::move(e));
  }
  if (!result.ok()) {
    m.stop = result.status().message();
    return m;
  }
  const CalibrationResult& cr = result.value();
  m.stop = cr.budget_exhausted ? "budget exhausted" : "passes done";
  const std::size_t t = c.calibration_tests().front();
  const EvalResult& fitted = cr.final_runs[t];
  m.found = fitted.ok;
  // The surrogates' optimum, not the luckiest run, with its preparation in the study's knob.
  const PreparationSettings prep = cr.groups[c.tests[t].group].preparation;
  const DensityKnob k = study_knob(c);
  m.chosen = {cr.eta_r, prep.sigmaA_kPa > 0 ? prep.sigmaA_kPa / k.sigmaA_max_kPa
                        : cr.phi_c_deg > k.phi_c_comp_min_deg
                            ? -(cr.phi_c_deg - prep.phi_c_comp_deg) / (cr.phi_c_deg - k.phi_c_comp_min_deg) : 0.0,
              cr.phi_c_deg};
  m.chosen_objective = objective_of(residuals(fitted, calibration_test(c), c));
  m.chosen_n0 = fitted.n0;
  reevaluate(s, m);  // cache hits: the same keys as its uncertainty runs
  return m;
}

// --- the Table 2 parameters, as a yardstick ----------------------------------------------------

std::optional<double> reference(const CalibrationConfig& c, const std::string& key) {
  for (const auto& [k, v] : c.reference)
    if (k == key) return v;
  return std::nullopt;
}

// The published parameters at the study's fidelity: the misfit that the true parameters reach,
// i.e. how low an honest optimiser can expect to go. No search; seed 1 plus the re-evaluation.
std::optional<MethodResult> run_reference(Scorer& s) {
  const CalibrationConfig& c = s.config();
  const auto eta = reference(c, "eta_r"), phi = reference(c, "phi_c_deg"), sa = reference(c, "sigmaA_kPa");
  const double sa_max = study_knob(c).sigmaA_max_kPa;
  if (!eta || !phi || !sa || !(sa_max > 0)) return std::nullopt;
  MethodResult m;
  m.method = "table2";
  Params p;
  p.eta_r = *eta;
  p.phi_c_deg = *phi;
  p.knob = std::clamp(*sa / sa_max, -1.0, 1.0);  // σA = k·σA,max (config.hpp)
  Evaluation ev = s.score(m.method, "reference", p, c.sample.seed);
  m.found = ev.run.ok;
  m.chosen = p;
  m.chosen_objective = ev.run.ok ? ev.objective : std::nan("");
  m.chosen_n0 = ev.run.n0;
  m.reeval.push_back(std::move(ev));  // written to the CSV with role "reference"
  m.reeval.back().role = "reference";
  reevaluate(s, m);
  m.stop = "no search";
  return m;
}

// --- output -------------------------------------------------------------------------------

std::string num(double v, const char* f = "%.6g") {
  if (!std::isfinite(v)) return "nan";
  char b[40];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

double mean_reeval(const MethodResult& m) {
  double s = 0;
  int n = 0;
  for (const Evaluation& e : m.reeval)
    if (e.role == "reevaluation" && e.run.ok) s += e.objective, ++n;
  return n ? s / n : std::nan("");
}

double reeval_at(const MethodResult& m, int k) {
  int seen = 0;
  for (const Evaluation& e : m.reeval)
    if (e.role == "reevaluation" && ++seen == k) return e.run.ok ? e.objective : std::nan("");
  return std::nan("");
}

void write_evaluation_row(std::ostream& o, const CalibrationConfig& c, const Evaluation& e) {
  const PreparationSettings ps = knob_to_preparation(study_knob(c), e.run.params);
  o << e.method << ',' << e.role << ',' << e.index << ',' << e.repeat << ',' << e.run.stage << ',' << e.run.seed << ','
    << num(e.run.params.eta_r) << ',' << num(e.run.params.knob) << ',' << num(e.run.params.phi_c_deg) << ','
    << num(ps.sigmaA_kPa) << ',' << num(ps.phi_c_comp_deg) << ',' << e.run.ok << ',' << num(e.objective) << ','
    << num(e.res.rms_q_rel) << ',' << num(e.res.rms_eps_v_pct) << ',' << num(e.run.n0) << ','
    << num(e.run.phi_residual_deg) << ',' << num(e.run.phi_peak_deg) << ',' << num(e.run.wall_s, "%.2f") << ','
    << e.run.from_cache << '\n';
}

Status write_evaluations(const std::string& file, const CalibrationConfig& c, const std::vector<MethodResult>& all) {
  std::ofstream o(file);
  o << "method,role,evaluation,repeat,stage,seed,eta_r,knob,phi_c_deg,sigmaA_kPa,phi_c_comp_deg,ok,objective,"
       "rms_q_rel,rms_eps_v_pct,n0,phi_residual_deg,phi_peak_deg,wall_s,from_cache\n";
  for (const MethodResult& m : all) {
    for (const Evaluation& e : m.search) write_evaluation_row(o, c, e);
    for (const Evaluation& e : m.reeval) write_evaluation_row(o, c, e);
  }
  if (!o) return Status::Error(ErrorCode::kIo, "could not write " + file);
  return Status::Ok();
}

struct ReferenceValues {
  double eta_r, phi_c_deg, n0;
};

ReferenceValues references(const CalibrationConfig& c) {
  const double nan = std::nan("");
  return {reference(c, "eta_r").value_or(nan), reference(c, "phi_c_deg").value_or(nan),
          reference(c, "n0").value_or(calibration_test(c).n0.value_or(nan))};
}

Status write_summary_csv(const std::string& file, const CalibrationConfig& c, const std::vector<MethodResult>& all) {
  const ReferenceValues ref = references(c);
  std::ofstream o(file);
  o << "method,search_evaluations,best_raw_objective,reeval_seed2,reeval_seed3,reeval_mean,eta_r,knob,phi_c_deg,n0,"
       "d_eta_r,d_phi_c_deg,d_n0,dem_wall_s,stop\n";
  for (const MethodResult& m : all) {
    o << m.method << ',' << m.distinct_runs << ',' << num(m.chosen_objective) << ',' << num(reeval_at(m, 1)) << ','
      << num(reeval_at(m, 2)) << ',' << num(mean_reeval(m)) << ',' << num(m.chosen.eta_r) << ',' << num(m.chosen.knob)
      << ',' << num(m.chosen.phi_c_deg) << ',' << num(m.chosen_n0) << ',' << num(m.chosen.eta_r - ref.eta_r) << ','
      << num(m.chosen.phi_c_deg - ref.phi_c_deg) << ',' << num(m.chosen_n0 - ref.n0) << ','
      << num(m.dem_wall_s, "%.1f") << ",\"" << m.stop << "\"\n";
  }
  if (!o) return Status::Error(ErrorCode::kIo, "could not write " + file);
  return Status::Ok();
}

std::string with_error(double v, double ref, const char* f) {
  if (!std::isfinite(v)) return "n/a";
  std::string s = num(v, f);
  if (std::isfinite(ref)) s += " (" + std::string(v - ref >= 0 ? "+" : "") + num(v - ref, f) + ")";
  return s;
}

std::string summary_markdown(const CalibrationConfig& c, const std::vector<MethodResult>& all) {
  const ReferenceValues ref = references(c);
  std::ostringstream s;
  s << "| method | evaluations | best raw objective (seed " << c.sample.seed << ") | re-evaluated: seed "
    << c.sample.seed + 1 << ", seed " << c.sample.seed + 2 << " (mean) | ηr (Δ) | knob | φc ° (Δ) | n0 (Δ) | DEM wall (s) | stop |\n"
    << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const MethodResult& m : all) {
    s << "| " << m.method << " | " << m.distinct_runs << " | " << num(m.chosen_objective, "%.4f") << " | "
      << num(reeval_at(m, 1), "%.4f") << ", " << num(reeval_at(m, 2), "%.4f") << " (" << num(mean_reeval(m), "%.4f")
      << ") | " << with_error(m.chosen.eta_r, ref.eta_r, "%.3f") << " | " << num(m.chosen.knob, "%+.3f") << " | "
      << with_error(m.chosen.phi_c_deg, ref.phi_c_deg, "%.2f") << " | " << with_error(m.chosen_n0, ref.n0, "%.4f")
      << " | " << num(m.dem_wall_s, "%.0f") << " | " << m.stop << " |\n";
  }
  s << "\nΔ: against the reference of " << c.file << " (ηr " << num(ref.eta_r) << ", φc " << num(ref.phi_c_deg)
    << "°, n0 " << num(ref.n0) << "). N = " << c.fidelity.n_particles << ", I = " << num(c.fidelity.inertia_number)
    << ". Objective: RMS(q)/q_peak + RMS(εv)/εv range of the calibration test (metrics.hpp); a failed run scores "
    << num(kFailedObjective) << ".\n";
  return s.str();
}

Status write_text(const std::string& file, const std::string& text) {
  std::ofstream o(file);
  o << text;
  if (!o) return Status::Error(ErrorCode::kIo, "could not write " + file);
  return Status::Ok();
}

// --- command line -----------------------------------------------------------------------------

// The methods list, checked: an unknown name is bad input, not a silent skip.
std::string check_methods(const std::vector<std::string>& methods) {
  for (const std::string& m : methods)
    if (m != "calibrate" && m != "table2" && !algorithm_of(m))
      return "unknown method '" + m + "'; expected calibrate, table2, neldermead, bobyqa or cobyla";
  return {};
}

std::vector<MethodResult> run_methods(const Options& opt, const CalibrationConfig& config, MpiPool& pool) {
  Evaluator evaluator(config, opt.cache);
  evaluator.set_pool(&pool);  // under mpirun every batch goes to the workers
  Scorer scorer(config, evaluator);
  std::vector<MethodResult> all;
  for (const std::string& name : opt.methods) {
    const auto t0 = std::chrono::steady_clock::now();
    std::fprintf(stderr, "optimiser_study: %s\n", name.c_str());
    if (name == "calibrate") {
      all.push_back(run_staged(config, opt.cache, scorer, pool));
    } else if (name == "table2") {
      auto m = run_reference(scorer);
      if (!m) {
        std::fprintf(stderr, "optimiser_study: table2 skipped: the config's reference lacks eta_r, phi_c_deg or sigmaA_kPa\n");
        continue;
      }
      all.push_back(std::move(*m));
    } else {
      all.push_back(run_local(scorer, name, *algorithm_of(name), opt.budget));
      reevaluate(scorer, all.back());
    }
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "optimiser_study: %s done in %.0f s (%s)\n", name.c_str(), dt, all.back().stop.c_str());
  }
  return all;
}

}  // namespace

int main(int argc, char** argv) {
  MpiPool pool(&argc, &argv);  // a pool of one unless launched by mpirun or srun
  CLI::App app{"grainfit optimiser study: local NLopt methods on the raw DEM misfit against calibrate's staged procedure"};
  Options opt;
  app.add_option("--config", opt.config, "calibration file (sand.json)")->capture_default_str();
  app.add_option("--out", opt.out, "folder for evaluations.csv, summary.csv and summary.md")->capture_default_str();
  app.add_option("--cache", opt.cache, "evaluation cache folder (reruns read it)")->capture_default_str();
  app.add_option("--budget", opt.budget, "objective evaluations per local method")->check(CLI::Range(4, 10000))->capture_default_str();
  app.add_option("--parallel", opt.parallel, "DEM evaluations at once (calibrate's batches)")->check(CLI::Range(1, 256))->capture_default_str();
  app.add_option("--methods", opt.methods, "calibrate, table2, neldermead, bobyqa, cobyla")->delimiter(',')->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = pool.rank() == 0 ? app.exit(e) : e.get_exit_code();
    return code == 0 ? 0 : 2;
  }
  if (const std::string problem = check_methods(opt.methods); !problem.empty()) {
    std::fprintf(stderr, "optimiser_study: --methods: %s\n", problem.c_str());
    return 2;
  }
  // Reading a config probes its output folder (creates and removes it): rank 0 first, then the
  // workers one after another, never two at once.
  std::optional<Result<CalibrationConfig>> config_or;
  if (pool.rank() == 0) config_or = load_calibration_config(opt.config);
  if (!pool.agree(config_or ? config_or->ok() : true)) {
    if (pool.rank() == 0) std::fprintf(stderr, "optimiser_study: %s\n", config_or->status().message().c_str());
    return 2;
  }
  pool.in_turn([&] { config_or = load_calibration_config(opt.config); });
  if (!config_or->ok()) {
    std::fprintf(stderr, "optimiser_study: %s\n", config_or->status().message().c_str());
    pool.abort(2);  // rank 0 read it: this rank sees other files
  }
  CalibrationConfig config = std::move(*config_or).value();
  config.optimiser.parallel = opt.parallel;
  // Under mpirun the workers compute the evaluations of every method (each rank read the same
  // config); the local methods ask for one point at a time, so only calibrate's batches and the
  // re-evaluations spread.
  if (pool.rank() != 0) {
    const Evaluator worker(config, "");
    pool.serve([&](const std::string& job) { return worker.compute(job); });
    return 0;
  }
  pool.open();
  std::error_code ec;
  fs::create_directories(opt.out, ec);
  if (ec) {
    std::fprintf(stderr, "optimiser_study: --out %s: %s\n", opt.out.c_str(), ec.message().c_str());
    return 2;
  }
  std::fprintf(stderr, "optimiser_study: %s (N = %zu, I = %g), budget %d per local method, cache %s\n", opt.config.c_str(),
               config.fidelity.n_particles, config.fidelity.inertia_number, opt.budget, opt.cache.c_str());
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<MethodResult> all = run_methods(opt, config, pool);
  const std::string md = summary_markdown(config, all);
  for (const Status& s : {write_evaluations(opt.out + "/evaluations.csv", config, all),
                          write_summary_csv(opt.out + "/summary.csv", config, all), write_text(opt.out + "/summary.md", md)})
    if (!s) {
      std::fprintf(stderr, "optimiser_study: %s\n", s.message().c_str());
      return 1;
    }
  std::printf("%s", md.c_str());
  std::fprintf(stderr, "optimiser_study: %.0f s wall; wrote %s/{evaluations.csv,summary.csv,summary.md}\n",
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), opt.out.c_str());
  for (const MethodResult& m : all)
    if (!m.found) return 1;
  return 0;
}
