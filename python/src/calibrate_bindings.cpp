// grainfit.evaluate and grainfit.calibrate: one calibration evaluation (the callback a Bayesian
// calibration such as GrainLearning needs) and the whole staged calibration.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "interrupt.hpp"
#include "convert.hpp"
#include "eval_params.hpp"
#include "grainfit/calibrate/metrics.hpp"
#include "grainfit/calibrate/run_calibration.hpp"
#include "grainfit/calibrate/strain_measure.hpp"
#include "grainfit/scene/scene.hpp"

namespace py = pybind11;

namespace grainfit::python {
namespace {

using namespace grainfit::calibrate;

/// NaN (an undrained test's φp error, a window without points) as None.
py::object number_or_none(double v) { return std::isfinite(v) ? py::object(py::float_(v)) : py::object(py::none()); }

py::dict curve_dict(const std::vector<double>& eps_a, const std::vector<double>& q, const std::vector<double>& eps_v,
                    const std::vector<double>& p) {
  py::dict d;
  d["eps_a_pct"] = to_array(eps_a);
  d["q_kPa"] = to_array(q);
  d["eps_v_pct"] = to_array(eps_v);
  d["p_kPa"] = to_array(p);
  return d;
}

/// The laboratory side of a test: its mean curve on the 0.1 % grid, in its file's measure.
py::dict lab_dict(const LabTest& t, const CalibrationConfig& c) {
  py::dict d = curve_dict(t.eps_a_pct, t.q_kPa, t.eps_v_pct, t.p_kPa);
  d["strain_measure"] = std::string(measure_name(t.strain_measure));
  d["kind"] = t.kind;
  d["Pc_kPa"] = t.Pc_kPa;
  d["n0"] = t.n0 ? py::object(py::float_(*t.n0)) : py::object(py::none());
  const LabMetrics m = lab_metrics(t, c);
  d["phi_peak_deg"] = number_or_none(m.phi_peak_deg);
  d["phi_residual_deg"] = number_or_none(m.phi_residual_deg);
  d["q_peak_kPa"] = number_or_none(m.q_peak_kPa);
  d["strain_range_pct"] = py::make_tuple(c.strain_range_pct.lo, c.strain_range_pct.hi);
  return d;
}

py::dict result_dict(const EvalResult& r, const EvalRequest& req, const CalibrationConfig& c) {
  py::dict d;
  d["test"] = r.test;
  d["group"] = r.group;
  d["seed"] = r.seed;
  d["ok"] = r.ok;
  d["error"] = r.error;
  const PreparationSettings prep = knob_to_preparation(req.knob, req.params);
  d["params"] = py::dict(py::arg("eta_r") = r.params.eta_r, py::arg("phi_c_deg") = r.params.phi_c_deg,
                         py::arg("knob") = r.params.knob, py::arg("sigmaA_kPa") = prep.sigmaA_kPa,
                         py::arg("phi_c_comp_deg") = prep.phi_c_comp_deg);
  d["Pc_kPa"] = r.Pc_kPa;
  d["kind"] = r.kind;
  d["n_after_compaction"] = r.n_after_compaction;
  d["n0"] = r.n0;
  d["phi_peak_deg"] = r.phi_peak_deg;
  d["phi_residual_deg"] = number_or_none(r.phi_residual_deg);
  d["max_contraction_pct"] = r.max_contraction_pct;
  d["q_peak_kPa"] = r.q_peak_kPa;
  d["steps"] = r.steps;
  d["wall_s"] = r.wall_s;
  d["from_cache"] = r.from_cache;
  d["key"] = r.key;
  // As the cell integrates them (logarithmic strains), and in the test file's measure.
  d["curve"] = curve_dict(r.eps_a_pct, r.q_kPa, r.eps_v_pct, r.p_kPa);
  const LabTest& t = *req.test;
  d["lab"] = lab_dict(t, c);
  if (!r.ok) {
    d["curve_in_test_measure"] = py::none();
    d["sim_metrics"] = py::none();
    d["residuals"] = py::none();
    return d;
  }
  const SimCurve sc = in_test_measure(r, t);
  d["curve_in_test_measure"] = curve_dict(sc.eps_a_pct, sc.q_kPa, sc.eps_v_pct, sc.p_kPa);
  const SimMetrics sm = sim_metrics(r, t, c);
  d["sim_metrics"] = py::dict(py::arg("phi_peak_deg") = number_or_none(sm.phi_peak_deg),
                              py::arg("phi_residual_deg") = number_or_none(sm.phi_residual_deg));
  const Residuals res = residuals(r, t, c);
  d["residuals"] = py::dict(
      py::arg("phi_peak_error_deg") = number_or_none(res.phi_peak_error_deg),
      py::arg("phi_residual_error_deg") = number_or_none(res.phi_residual_error_deg),
      py::arg("rms_q_over_q_peak") = number_or_none(res.rms_q_rel), py::arg("rms_eps_v_pct") = number_or_none(res.rms_eps_v_pct),
      py::arg("rms_p_over_Pc") = number_or_none(res.rms_p_rel), py::arg("n0_sim") = number_or_none(res.n0_sim),
      py::arg("n0_exp") = number_or_none(res.n0_exp), py::arg("objective") = number_or_none(res.objective));
  return d;
}

CalibrationConfig load_or_raise(const std::string& file, const CalibrationOptions& o) {
  auto config = load_calibration(file, o);
  if (!config.ok()) throw py::value_error(config.status().message());
  return std::move(config).value();
}

py::list evaluate(const std::string& file, const std::string& params_json, const std::vector<std::string>& tests,
                  std::uint64_t seed, bool quick, const std::string& cache_dir, int parallel, std::size_t n_particles) {
  if (parallel < 0 || parallel > 256) throw py::value_error("parallel = " + std::to_string(parallel) + " is out of range; allowed: [1, 256] (0: the config's)");
  if (n_particles != 0 && (n_particles < 50 || n_particles > 5'000'000))
    throw py::value_error("n_particles = " + std::to_string(n_particles) + " is out of range; allowed: [50, 5000000] (0: the config's)");
  const CalibrationConfig config = load_or_raise(file, CalibrationOptions{quick, parallel, 0});
  auto groups = read_eval_params(params_json, "params", config);
  if (!groups.ok()) throw py::value_error(groups.status().message());
  // Which tests: the named ones, or every calibration test.
  std::vector<std::size_t> chosen;
  if (tests.empty()) {
    chosen = config.calibration_tests();
  } else {
    for (const std::string& name : tests) {
      std::size_t k = 0;
      while (k < config.tests.size() && config.tests[k].name != name) ++k;
      if (k == config.tests.size()) {
        std::string known;
        for (const LabTest& t : config.tests) known += (known.empty() ? "" : ", ") + t.name;
        throw py::value_error("tests: '" + name + "' is not a test of " + file + "; its tests: " + known);
      }
      chosen.push_back(k);
    }
  }
  std::vector<EvalRequest> requests;
  for (std::size_t k : chosen) {
    const LabTest& t = config.tests[k];
    const GroupParams& g = groups.value()[t.group];
    EvalRequest r;
    r.params = g.params;
    r.test = &t;
    r.knob = g.knob;
    r.seed = seed;
    r.n_particles = n_particles;
    r.stage = "python";
    r.group = config.groups[t.group].name;
    requests.push_back(r);
  }
  std::vector<EvalResult> results;
  // The runs take minutes at full fidelity and touch nothing of Python's: they run without the
  // GIL, and Ctrl-C stops them between records (the stopped runs are not cached).
  Evaluator evaluator(config, cache_dir);
  run_interruptible([&] { results = evaluator.run(requests); }, [&] { evaluator.request_stop(); });
  py::list out;
  for (std::size_t k = 0; k < results.size(); ++k) out.append(result_dict(results[k], requests[k], config));
  return out;
}

py::dict calibrate_config(const std::string& file, bool quick, int parallel, std::size_t size_check,
                          const std::string& output) {
  if (parallel < 0 || parallel > 256) throw py::value_error("parallel = " + std::to_string(parallel) + " is out of range; allowed: [1, 256] (0: the config's)");
  if (size_check != 0 && (size_check < 50 || size_check > 5'000'000))
    throw py::value_error("size_check = " + std::to_string(size_check) + " is out of range; allowed: [50, 5000000] (0: the config's)");
  const auto t0 = std::chrono::steady_clock::now();
  CalibrationConfig config = load_or_raise(file, CalibrationOptions{quick, parallel, size_check});
  if (!output.empty()) {
    if (const std::string problem = output_folder_problem(output); !problem.empty())
      throw py::value_error("output '" + output + "' " + problem);
    config.output_dir = output;
  }
  // One calibration per output folder, as for the command.
  auto lock = OutputFolderLock::acquire(config.output_dir);
  if (!lock.ok()) throw py::value_error(file + ": " + lock.status().message());
  Result<CalibrationRun> run = Status::Invalid("unset");
  Evaluator evaluator(config, config.output_dir + "/evaluations");
  const double setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Ctrl-C stops the evaluations between records; no report is written, and the finished
  // evaluations stay in the cache for the next call.
  run_interruptible([&] { run = calibrate_and_report(config, evaluator, quick, setup_s); },
                    [&] { evaluator.request_stop(); });
  if (!run.ok()) throw std::runtime_error(run.status().message());
  py::dict d;
  d["report_json"] = run.value().report_json;
  d["summary"] = run.value().summary;
  d["output_dir"] = config.output_dir;
  return d;
}

/// Every test of a config with its laboratory curve, without running anything.
py::list lab_tests(const std::string& file, bool quick) {
  const CalibrationConfig config = load_or_raise(file, CalibrationOptions{quick, 0, 0});
  py::list out;
  for (const LabTest& t : config.tests) {
    py::dict d = lab_dict(t, config);
    d["test"] = t.name;
    d["group"] = config.groups[t.group].name;
    d["role"] = t.calibration() ? "calibration" : "validation";
    d["eps_a_max_pct"] = t.eps_a_max_pct;
    out.append(d);
  }
  return out;
}

}  // namespace

void add_calibrate_bindings(py::module_& m) {
  m.def("_lab_tests", &lab_tests, py::arg("config"), py::arg("quick"), "The tests of a config (see grainfit.lab_tests).");
  m.def("_evaluate", &evaluate, py::arg("config"), py::arg("params_json"), py::arg("tests"), py::arg("seed"),
        py::arg("quick"), py::arg("cache_dir"), py::arg("parallel"), py::arg("n_particles"),
        "One calibration evaluation per test (see grainfit.evaluate).");
  m.def("_calibrate", &calibrate_config, py::arg("config"), py::arg("quick"), py::arg("parallel"),
        py::arg("size_check"), py::arg("output"), "The staged calibration (see grainfit.calibrate).");
}

}  // namespace grainfit::python
