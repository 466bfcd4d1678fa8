#include "grainfit/calibrate/evaluator.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "grainfit/build_info.hpp"
#include "grainfit/fnv1a.hpp"
#include "grainfit/paths.hpp"
#include "grainfit/preparation.hpp"
#include "grainfit/sample.hpp"
#include "grainfit/calibrate/eval_message.hpp"
#include "grainfit/calibrate/mpi_pool.hpp"
#include "grainfit/calibrate/number_text.hpp"
#include "grainfit/calibrate/seed_mean.hpp"
#include "grainfit/calibrate/strain_measure.hpp"
#include "grainfit/scene/atomic_file.hpp"

namespace grainfit::calibrate {
namespace fs = std::filesystem;

PreparationSettings knob_to_preparation(const DensityKnob& knob, const Params& p) {
  PreparationSettings s;
  s.phi_c_comp_deg = p.phi_c_deg;
  if (p.knob > 0) {
    s.sigmaA_kPa = p.knob * knob.sigmaA_max_kPa;
  } else if (p.knob < 0) {  // k = −1: the lowest φc,comp; k = 0: φc itself
    const double lo = std::min(knob.phi_c_comp_min_deg, p.phi_c_deg);
    s.phi_c_comp_deg = p.phi_c_deg + p.knob * (p.phi_c_deg - lo);
  }
  return s;
}

double shear_end_log_pct(const LabTest& t) {
  // The largest strain of the test, as the log strain the cell reaches, rounded up to 0.01 %
  // (so that the same test in another measure asks for the same run) plus 0.05 %, so that the
  // converted simulation covers the test's last point.
  return std::ceil(100 * log_from_measure_pct(t.eps_a_max_pct, t.strain_measure) - 1e-6) / 100 + 0.05;
}

namespace {

// The progress callback of a run: between records, a stop request (Evaluator::request_stop)
// ends it.
auto until_stopped(const std::atomic<bool>& stop) {
  return [&stop](const auto&) { return !stop.load(); };
}

// Keys and the cache hold doubles exactly (17 significant digits round-trip).
std::string exact_text(double v) { return number_text(v, "%.17g"); }

nlohmann::json result_json(const EvalResult& r) {
  nlohmann::json j;
  j["key"] = r.key;
  j["stage"] = r.stage;
  j["test"] = r.test;
  j["group"] = r.group;
  j["prepare_only"] = r.prepare_only;
  j["n_particles"] = r.n_particles;
  j["params"] = {{"eta_r", r.params.eta_r}, {"knob", r.params.knob}, {"phi_c_deg", r.params.phi_c_deg}};
  j["seed"] = r.seed;
  j["Pc_kPa"] = r.Pc_kPa;
  j["kind"] = r.kind;
  j["ok"] = r.ok;
  j["error"] = r.error;
  j["metrics"] = {{"n_after_compaction", r.n_after_compaction}, {"n0", r.n0}, {"phi_peak_deg", r.phi_peak_deg},
                  {"phi_residual_deg", r.phi_residual_deg}, {"max_contraction_pct", r.max_contraction_pct},
                  {"q_peak_kPa", r.q_peak_kPa}, {"max_servo_error_pct", r.max_servo_error_pct},
                  {"max_isochoric_error", r.max_isochoric_error}};
  j["curve"] = {{"eps_a_pct", r.eps_a_pct}, {"q_kPa", r.q_kPa}, {"eps_v_pct", r.eps_v_pct}, {"p_kPa", r.p_kPa}};
  j["wall_s"] = r.wall_s;
  j["steps"] = r.steps;
  return j;
}

}  // namespace

std::string to_json_text(const EvalResult& r) { return result_json(r).dump(1); }

Result<EvalResult> eval_from_json_text(const std::string& text) {
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    EvalResult r;
    r.key = j.at("key");
    r.stage = j.at("stage");
    r.test = j.at("test");
    r.group = j.value("group", "");
    r.prepare_only = j.value("prepare_only", false);
    r.n_particles = j.value("n_particles", std::size_t{0});
    r.params = {j.at("params").at("eta_r"), j.at("params").at("knob"), j.at("params").at("phi_c_deg")};
    r.seed = j.at("seed");
    r.Pc_kPa = j.at("Pc_kPa");
    r.kind = j.at("kind");
    r.ok = j.at("ok");
    r.error = j.at("error");
    const auto& m = j.at("metrics");
    r.n_after_compaction = m.at("n_after_compaction");
    r.n0 = m.at("n0");
    r.phi_peak_deg = m.at("phi_peak_deg");
    r.phi_residual_deg = m.at("phi_residual_deg").is_null() ? std::nan("") : m.at("phi_residual_deg").get<double>();
    r.max_contraction_pct = m.at("max_contraction_pct");
    r.q_peak_kPa = m.at("q_peak_kPa");
    r.max_servo_error_pct = m.value("max_servo_error_pct", 0.0);
    r.max_isochoric_error = m.value("max_isochoric_error", 0.0);
    const auto& c = j.at("curve");
    r.eps_a_pct = c.at("eps_a_pct").get<std::vector<double>>();
    r.q_kPa = c.at("q_kPa").get<std::vector<double>>();
    r.eps_v_pct = c.at("eps_v_pct").get<std::vector<double>>();
    r.p_kPa = c.at("p_kPa").get<std::vector<double>>();
    r.wall_s = j.at("wall_s");
    r.steps = j.at("steps");
    return r;
  } catch (const std::exception& e) {
    return Status::Error(ErrorCode::kIo, std::string("corrupt evaluation cache entry: ") + e.what());
  }
}

Evaluator::Evaluator(const CalibrationConfig& config, std::string cache_dir)
    : config_(config), cache_dir_(std::move(cache_dir)) {
  // Test hook only (tests/calibrate/test_mpi_cli.cpp): not a setting of the calibration.
  if (const char* v = std::getenv("GRAINFIT_TEST_ABORT_AFTER")) abort_after_ = std::max(0, std::atoi(v));
}

std::string Evaluator::key_of(const EvalRequest& r) const {
  // Everything that changes the DEM run, printed exactly. The shear's end and the φ0 window
  // are logarithmic strains (what the cell integrates), whatever the file's measure.
  const CalibrationConfig& c = config_;
  std::ostringstream s;
  // The preparation by what it does (σA, φc,comp), not by the knob that names it: two knobs
  // that ask for the same compaction share their runs.
  const PreparationSettings prep = knob_to_preparation(r.knob, r.params);
  // The trajectory version first, and the build's arithmetic: a cache made by code whose runs
  // differ is never read.
  s << "v2.t" << kTrajectoryVersion << kArithmeticTag << "|eta_r=" << exact_text(r.params.eta_r) << "|sigmaA_kPa=" << exact_text(prep.sigmaA_kPa)
    << "|phi_c_comp=" << exact_text(prep.phi_c_comp_deg) << "|phi_c=" << exact_text(r.params.phi_c_deg) << "|seed=" << r.seed << "|Pc=" << exact_text(r.test->Pc_kPa);
  // The shear's inertia number only for a shear (whose key reads as it always did): the
  // preparation's rates are its own (compaction_strain_rate_per_s, or the two-rate protocol),
  // so a preparation-only run is the same run at any fidelity.inertia_number.
  if (r.prepare_only) s << "|prepare_only";
  else s << "|kind=" << r.test->kind << "|eps_max_log=" << exact_text(shear_end_log_pct(*r.test));
  s << "|N=" << (r.n_particles ? r.n_particles : c.fidelity.n_particles);
  if (!r.prepare_only) s << "|I=" << exact_text(c.fidelity.inertia_number);
  s << "|dts=" << exact_text(c.fidelity.dt_safety) << "|Ec=" << exact_text(c.fixed.Ec_Pa)
    << "|as=" << exact_text(c.fixed.alpha_s) << "|ar=" << exact_text(c.fixed.alpha_r) << "|atw=" << exact_text(c.fixed.alpha_tw)
    << "|frag=" << c.fixed.fragile_adhesion << "|rmin=" << exact_text(c.sample.radius_min_m)
    << "|rmax=" << exact_text(c.sample.radius_max_m) << "|rho=" << exact_text(c.sample.density_kg_m3)
    << "|cloud=" << exact_text(c.sample.cloud_solid_fraction);
  for (const auto& g : c.sample.gradation) s << "|g=" << exact_text(g.diameter_m) << ":" << exact_text(g.finer_pct);
  if (c.fidelity.compaction_strain_rate_per_s > 0) s << "|crate=" << exact_text(c.fidelity.compaction_strain_rate_per_s);
  s << "|tf=" << exact_text(c.sample.truncate_fine_pct) << "|tc=" << exact_text(c.sample.truncate_coarse_pct)
    << "|ls=" << exact_text(c.sample.length_scale);
  const std::string text = s.str();
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(fnv1a(text.data(), text.size())));
  return hex;
}

Result<std::shared_ptr<const PreparedSample>> Evaluator::prepared_sample(const EvalRequest& req) const {
  // A copy of the one this process made for an earlier run that asked for the same
  // (prepared_cache.hpp), or a new one. Keyed as the preparation-only run of this request.
  EvalRequest as_preparation = req;
  as_preparation.prepare_only = true;
  const std::string key = key_of(as_preparation);
  if (std::shared_ptr<const PreparedSample> kept = prepared_.find(key)) {
    ++reused_preparations_;
    return kept;
  }
  SampleOptions so = config_.sample;
  so.n_particles = req.n_particles ? req.n_particles : config_.fidelity.n_particles;
  so.seed = req.seed;
  auto cloud = make_cloud(so);
  if (!cloud.ok()) return cloud.status();
  ContactModel model = config_.fixed;
  model.eta_r = req.params.eta_r;
  model.friction_angle_rad = deg_to_rad(req.params.phi_c_deg);
  SimulationOptions opt;
  opt.threads = 1;  // evaluations run side by side, one core each
  opt.dt_safety = config_.fidelity.dt_safety;
  auto sim_or = Simulation::create(cloud.value().particles, cloud.value().cell, model, opt);
  if (!sim_or.ok()) return sim_or.status();
  Simulation sim = std::move(sim_or).value();
  const PreparationSettings ps = knob_to_preparation(req.knob, req.params);
  CompactionOptions co;
  co.Pc_Pa = 1e3 * req.test->Pc_kPa;
  co.sigmaA_Pa = 1e3 * ps.sigmaA_kPa;
  if (ps.phi_c_comp_deg != req.params.phi_c_deg) co.friction_comp_rad = deg_to_rad(ps.phi_c_comp_deg);
  if (const double rate = config_.fidelity.compaction_strain_rate_per_s; rate > 0) {
    // The preparation takes its rates as inertia numbers at Pc: I = ε̇·d̄·sqrt(ρ/Pc).
    const double inertia = rate / strain_rate_for_inertia(sim.particles(), 1.0, co.Pc_Pa);
    co.fast_inertia_number = co.slow_inertia_number = inertia;
  }
  auto prep = prepare_sample(sim, co, until_stopped(stop_));
  if (!prep.ok()) return prep.status();
  auto made = std::make_shared<const PreparedSample>(PreparedSample{
      std::move(sim), prep.value().porosity_after_compaction, prep.value().porosity,
      prep.value().compaction_steps + prep.value().release_steps});
  prepared_.insert(key, made);
  return std::shared_ptr<const PreparedSample>(std::move(made));
}

EvalResult Evaluator::simulate(const EvalRequest& req) const {
  const auto t0 = std::chrono::steady_clock::now();
  EvalResult out;
  out.params = req.params;
  out.seed = req.seed;
  out.stage = req.stage;
  out.test = req.test->name;
  out.group = req.group;
  out.prepare_only = req.prepare_only;
  if (stop_) {
    out.error = "stopped by the caller";
    return out;
  }
  out.n_particles = req.n_particles;
  out.Pc_kPa = req.test->Pc_kPa;
  out.kind = req.test->kind;
  auto fail = [&](const Status& s) {
    out.ok = false;
    out.error = s.message();
    out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
  };
  const auto keep_going = until_stopped(stop_);
  auto prepared_or = prepared_sample(req);
  if (!prepared_or.ok()) return fail(prepared_or.status());
  const std::shared_ptr<const PreparedSample> prepared = std::move(prepared_or).value();
  out.n_after_compaction = prepared->n_after_compaction;
  out.n0 = prepared->n0;
  if (req.prepare_only) {
    out.ok = true;
    out.steps = prepared->steps;
    out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
  }
  Simulation sim = prepared->sim;
  PathOptions po;
  po.kind = req.test->kind == "drained" ? PathKind::kDrained : PathKind::kUndrained;
  po.Pc_Pa = 1e3 * req.test->Pc_kPa;
  po.inertia_number = config_.fidelity.inertia_number;
  po.eps_a_max = 1e-2 * shear_end_log_pct(*req.test);
  auto path = run_path(sim, po, 1e-2 * log_from_measure_pct(config_.residual_from_pct, req.test->strain_measure),
                       keep_going);
  if (!path.ok()) return fail(path.status());
  const PathResult& pr = path.value();
  out.ok = true;
  out.phi_peak_deg = pr.summary.phi_peak_deg;
  out.phi_residual_deg = pr.summary.phi_residual_deg;
  out.max_contraction_pct = 100 * pr.summary.max_contraction;
  out.q_peak_kPa = pr.summary.q_peak_Pa / 1e3;
  out.max_servo_error_pct = 100 * pr.summary.max_servo_error;
  out.max_isochoric_error = pr.summary.max_isochoric_error;
  for (const HistoryRow& h : pr.history) {
    out.eps_a_pct.push_back(100 * h.eps_a);
    out.q_kPa.push_back(h.q_Pa / 1e3);
    out.eps_v_pct.push_back(100 * h.eps_v);
    out.p_kPa.push_back(h.p_Pa / 1e3);
  }
  out.steps = prepared->steps + pr.steps;
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

std::vector<EvalResult> Evaluator::run(const std::vector<EvalRequest>& requests) {
  const int m = std::max(1, config_.fidelity.seeds_per_point);
  if (m == 1) return run_each(requests);
  // Every point becomes m runs, all in one batch, so that the pool spreads them over its ranks.
  std::vector<EvalRequest> expanded;
  expanded.reserve(requests.size() * static_cast<std::size_t>(m));
  for (const EvalRequest& r : requests)
    for (int j = 0; j < m; ++j) {
      EvalRequest s = r;
      s.seed = sub_seed(r.seed, j);
      expanded.push_back(std::move(s));
    }
  const std::vector<EvalResult> runs = run_each(expanded);
  std::vector<EvalResult> out;
  out.reserve(requests.size());
  for (std::size_t k = 0; k < requests.size(); ++k) {
    const auto first = runs.begin() + static_cast<std::ptrdiff_t>(k * static_cast<std::size_t>(m));
    EvalResult r = mean_of_seeds(std::vector<EvalResult>(first, first + m));
    r.seed = requests[k].seed;  // the point as the stage asked for it
    out.push_back(std::move(r));
  }
  return out;
}

void Evaluator::finish(const EvalRequest& req, EvalResult& r, int finished, int total) {
  r.key = key_of(req);
  if (stop_) {
    // Possibly cut short: not a result, so not stored.
    r.ok = false;
    r.error = "stopped by the caller";
    return;
  }
  // Stored at once, atomically: a kill between two evaluations loses nothing.
  const fs::path file = fs::path(cache_dir_) / (r.key + ".json");
  if (Status s = write_file_atomically(file, to_json_text(r)); !s)
    // The result itself is good and goes on; only a resumed run would have to compute it again.
    std::fprintf(stderr, "  warning: evaluation %s not cached: %s\n", r.key.c_str(), s.message().c_str());
  if (r.prepare_only)
    std::fprintf(stderr, "  %d/%d [%s] %s (%s) preparation only: knob %+.3f phi_c %.2f seed %llu: %s n0 %.4f (%.0f s)\n",
                 finished, total, r.stage.c_str(), r.test.c_str(), r.group.c_str(), r.params.knob, r.params.phi_c_deg,
                 static_cast<unsigned long long>(r.seed), r.ok ? "ok" : ("FAILED: " + r.error).c_str(), r.n0, r.wall_s);
  else
    std::fprintf(stderr, "  %d/%d [%s] %s (%s) eta_r %.4f knob %+.3f phi_c %.2f seed %llu: %s n0 %.4f phi_p %.2f phi_0 %.2f (%.0f s)\n",
                 finished, total, r.stage.c_str(), r.test.c_str(), r.group.c_str(), r.params.eta_r, r.params.knob,
                 r.params.phi_c_deg, static_cast<unsigned long long>(r.seed), r.ok ? "ok" : ("FAILED: " + r.error).c_str(),
                 r.n0, r.phi_peak_deg, r.phi_residual_deg, r.wall_s);
  if (!r.prepare_only && budget_ > 0) {
    ++shear_runs_done_;
    if (r.ok) shear_run_wall_s_ += r.wall_s, ++shear_runs_timed_;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
    const int left = std::max(0, budget_ - shear_runs_done_);
    const double per_run = shear_runs_timed_ ? shear_run_wall_s_ / shear_runs_timed_ : 0;
    const int at_once = pool_ && pool_->distributed() ? pool_->size() - 1 : std::max(1, config_.optimiser.parallel);
    // An upper bound: the stages stop when they settle, usually well before the budget.
    std::fprintf(stderr, "  progress: %d of at most %d shear runs, %.1f min elapsed, at most ~%.0f min left (%.0f s per run, %d at once)\n",
                 shear_runs_done_, budget_, elapsed / 60, left * per_run / at_once / 60, per_run, at_once);
  }
  if (progress_) progress_(r, finished, total);
  // The fault-injection hook of the resume test: the job ends as if a rank had died, after
  // this many evaluations are safely in the cache.
  if (abort_after_ > 0 && ++stored_ >= abort_after_) {
    std::fprintf(stderr, "calibrate: GRAINFIT_TEST_ABORT_AFTER=%d reached: aborting\n", abort_after_);
    std::fflush(stderr);
    if (pool_) pool_->abort(3);
    std::_Exit(3);
  }
}

std::string Evaluator::compute(const std::string& request_text) const {
  auto req = request_from_text(request_text, config_);
  if (!req.ok()) {
    EvalResult r;
    r.ok = false;
    r.error = req.status().message();
    return to_json_text(r);
  }
  EvalResult r = simulate(req.value());
  r.key = key_of(req.value());
  return to_json_text(r);
}

std::vector<EvalResult> Evaluator::run_each(const std::vector<EvalRequest>& requests) {
  std::vector<EvalResult> results(requests.size());
  std::vector<std::size_t> todo;
  std::vector<std::pair<std::size_t, std::size_t>> copies;  // (request, the identical request that runs)
  std::map<std::string, std::size_t> first_of_key;
  std::error_code ec;
  fs::create_directories(cache_dir_, ec);
  for (std::size_t k = 0; k < requests.size(); ++k) {
    const std::string key = key_of(requests[k]);
    // Two tests of one batch may ask for the very same run (same Pc and preparation, e.g. stage
    // 1's plain compaction): it runs once.
    if (auto [it, inserted] = first_of_key.emplace(key, k); !inserted) {
      copies.emplace_back(k, it->second);
      continue;
    }
    const fs::path file = fs::path(cache_dir_) / (key + ".json");
    std::ifstream in(file);
    if (in) {
      std::stringstream ss;
      ss << in.rdbuf();
      auto cached = eval_from_json_text(ss.str());
      if (cached.ok() && cached.value().key == key) {
        results[k] = std::move(cached).value();
        results[k].from_cache = true;
        if (!produced_.count(key)) from_disk_.insert(key);
        continue;
      }
    }
    todo.push_back(k);
  }
  // Longest first, so that the pool ends evenly: shear runs before the short preparation-only
  // runs, then more spheres first, then the longer shear. The order changes no result.
  auto n_of = [&](const EvalRequest& r) { return r.n_particles ? r.n_particles : config_.fidelity.n_particles; };
  std::stable_sort(todo.begin(), todo.end(), [&](std::size_t a, std::size_t b) {
    const EvalRequest &x = requests[a], &y = requests[b];
    if (x.prepare_only != y.prepare_only) return !x.prepare_only;
    if (n_of(x) != n_of(y)) return n_of(x) > n_of(y);
    if (!x.prepare_only) return shear_end_log_pct(*x.test) > shear_end_log_pct(*y.test);
    return false;
  });
  const int total = static_cast<int>(todo.size());
  int finished = 0;
  if (pool_ && pool_->distributed() && !todo.empty()) {
    // Rank 0 of an MPI pool: each run goes to the next free worker and comes back as a message;
    // this rank stores it. A request whose test is not in the config (none the stages make)
    // runs here.
    std::vector<std::string> jobs;
    std::vector<std::size_t> job_request, local;
    for (std::size_t k : todo) {
      if (!can_send(requests[k], config_)) {
        local.push_back(k);
        continue;
      }
      jobs.push_back(request_to_text(requests[k], config_));
      job_request.push_back(k);
    }
    pool_->run(jobs, [&](std::size_t j, const std::string& text) {
      const std::size_t k = job_request[j];
      auto parsed = eval_from_json_text(text);
      EvalResult r;
      if (parsed.ok()) {
        r = std::move(parsed).value();
      } else {
        r.ok = false;
        r.error = "the worker's result could not be read: " + parsed.status().message();
      }
      finish(requests[k], r, ++finished, total);
      results[k] = std::move(r);
    });
    for (std::size_t k : local) {
      EvalResult r = simulate(requests[k]);
      finish(requests[k], r, ++finished, total);
      results[k] = std::move(r);
    }
  } else {
    // A small pool of threads: each takes the next request; results land in their own slots.
    std::size_t next = 0;
    std::mutex take;
    auto worker = [&] {
      while (true) {
        std::size_t k;
        {
          std::lock_guard<std::mutex> lock(take);
          if (next >= todo.size()) return;
          k = todo[next++];
        }
        EvalResult r = simulate(requests[k]);
        {
          std::lock_guard<std::mutex> lock(print_mutex_);
          finish(requests[k], r, ++finished, total);
        }
        results[k] = std::move(r);
      }
    };
    const int threads = std::max(1, std::min<int>(config_.optimiser.parallel, static_cast<int>(todo.size())));
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
  }
  new_evaluations_ += static_cast<int>(todo.size());
  for (std::size_t k : todo) produced_.insert(results[k].key);
  for (auto [k, from] : copies) results[k] = results[from];
  // A result read from the cache or shared by two requests is labelled as this request asked.
  for (std::size_t k = 0; k < requests.size(); ++k) {
    results[k].stage = requests[k].stage;
    results[k].params = requests[k].params;
    results[k].test = requests[k].test->name;
    results[k].group = requests[k].group;
  }
  for (const EvalResult& r : results) all_.push_back(r);
  return results;
}

}  // namespace grainfit::calibrate
