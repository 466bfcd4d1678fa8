#include "grainfit/calibrate/report.hpp"

#include <cmath>
#include <cstdarg>
#include <set>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "grainfit/hdf5/hdf5_io.hpp"
#include "grainfit/plot/png_plot.hpp"

namespace grainfit::calibrate {
namespace fs = std::filesystem;

namespace {

nlohmann::json residual_json(const Residuals& r) {
  return {{"phi_peak_error_deg", r.phi_peak_error_deg}, {"phi_residual_error_deg", r.phi_residual_error_deg},
          {"rms_q_over_q_peak", r.rms_q_rel}, {"rms_eps_v_pct", r.rms_eps_v_pct}, {"rms_p_over_Pc", r.rms_p_rel},
          {"n0_sim", r.n0_sim}, {"n0_exp", std::isfinite(r.n0_exp) ? nlohmann::json(r.n0_exp) : nlohmann::json()},
          {"objective", r.objective}};
}

std::string line(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string line(const char* fmt, ...) {
  char b[512];
  va_list a;
  va_start(a, fmt);
  std::vsnprintf(b, sizeof b, fmt, a);
  va_end(a);
  return std::string(b) + "\n";
}

std::optional<double> reference_of(const CalibrationConfig& c, const std::string& key) {
  for (const auto& [k, v] : c.reference)
    if (k == key) return v;
  return std::nullopt;
}

Status write_text(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp);
    f << text;
    if (!f) return Status::Error(ErrorCode::kIo, "cannot write " + tmp.string());
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  return ec ? Status::Error(ErrorCode::kIo, "cannot rename " + tmp.string()) : Status::Ok();
}

Status figure(const LabTest& t, const EvalResult& sim, const fs::path& path) {
  using namespace plot;
  Figure fig;
  fig.width_px = 1500;
  fig.height_px = 560;
  fig.columns = 2;
  fig.title = t.name + " (" + t.kind + ", Pc = " + std::to_string(static_cast<int>(std::lround(t.Pc_kPa))) +
              " kPa): experiment vs calibrated DEM";
  const bool drained = t.kind == "drained";
  Panel q{.title = "Deviator stress", .x_label = "εa [%]", .y_label = "q [kPa]"};
  Panel second{.title = drained ? "Volumetric strain (contraction +)" : "Effective stress path",
               .x_label = drained ? "εa [%]" : "p′ [kPa]", .y_label = drained ? "εv [%]" : "q [kPa]"};
  int colour = 1;
  for (const Curve& c : t.replicates) {
    Series s{.label = "lab " + (c.test_id.empty() ? fs::path(c.file).stem().string() : c.test_id), .x = c.eps_a_pct, .y = c.q_kPa, .color = palette(colour)};
    s.dashed = true;
    q.series.push_back(s);
    Series s2 = s;
    if (drained) {
      s2.y = c.eps_v_pct;
    } else {
      s2.x = c.p_kPa;
      s2.y = c.q_kPa;
    }
    second.series.push_back(s2);
    ++colour;
  }
  Series dq{.label = "DEM", .x = sim.eps_a_pct, .y = sim.q_kPa, .color = palette(0)};
  q.series.push_back(dq);
  Series d2 = dq;
  if (drained) d2.y = sim.eps_v_pct;
  else d2.x = sim.p_kPa;
  second.series.push_back(d2);
  fig.panels = {q, second};
  return write_png(fig, path.string());
}

Table curve_table(const EvalResult& r) {
  Table t;
  t.names = {"eps_a_pct", "q_kPa", "eps_v_pct", "p_kPa"};
  t.units = {"%", "kPa", "%", "kPa"};
  t.columns = {r.eps_a_pct, r.q_kPa, r.eps_v_pct, r.p_kPa};
  return t;
}

}  // namespace

std::string summary_text(const CalibrationConfig& c, const CalibrationResult& r, const RunInfo& info) {
  std::string s;
  const ParameterUncertainty& u = r.uncertainty;
  s += line("\ngrainfit calibrate: %s%s", c.file.c_str(), info.quick ? "  (quick preset)" : "");
  s += line("%d distinct DEM evaluations (%d run now, %d from the cache), %.0f s wall", r.distinct_evaluations,
            info.new_evaluations, info.cached_evaluations, info.wall_time_s);
  s += line("\n%-26s %-22s %s", "parameter", "fitted (± seed noise)", c.reference.empty() ? "" : "reference");
  auto row = [&](const char* name, const char* key, double v, double err, const char* fmt, const char* err_fmt = nullptr) {
    if (!err_fmt) err_fmt = fmt;
    char fitted[64];
    if (std::isfinite(err)) std::snprintf(fitted, sizeof fitted, (std::string(fmt) + " ± " + err_fmt).c_str(), v, std::abs(err));
    else std::snprintf(fitted, sizeof fitted, fmt, v);
    const auto ref = reference_of(c, key);
    char refs[32] = "";
    if (ref) std::snprintf(refs, sizeof refs, fmt, *ref);
    s += line("%-26s %-22s %s", name, fitted, refs);
  };
  row("eta_r", "eta_r", r.fitted.eta_r, u.eta_r, "%.3f");
  row("phi_c_deg", "phi_c_deg", r.fitted.phi_c_deg, u.phi_c_deg, "%.2f");
  row("density knob k", "knob", r.fitted.knob, u.knob, "%+.3f", "%.3f");
  if (r.preparation.sigmaA_kPa > 0) row("  = sigmaA_kPa (compact.)", "sigmaA_kPa", r.preparation.sigmaA_kPa, NAN, "%.1f");
  else if (r.preparation.phi_c_comp_deg < r.fitted.phi_c_deg)
    row("  = phi_c_comp_deg", "phi_c_comp_deg", r.preparation.phi_c_comp_deg, NAN, "%.2f");
  else s += line("%-26s %-22s", "  = no adhesion or lubrication", "");
  row("n0 after preparation", "n0", r.calibration.n0, u.n0, "%.4f");
  s += line("%-26s Ec = %g kPa, alpha_s = %g, alpha_r = %g", "fixed", c.fixed.Ec_Pa / 1e3, c.fixed.alpha_s, c.fixed.alpha_r);
  if (!c.reference_source.empty()) s += line("reference: %s", c.reference_source.c_str());
  s += line("seed spread over %d samples: phi_0 %.2f deg, phi_p %.2f deg, n0 %.4f", u.seeds, u.phi_residual_deg,
            u.phi_peak_deg, u.n0);
  s += line("\n%-26s %9s %9s %10s %10s %8s %8s", "test", "dphi_0", "dphi_p", "rms q/qp", "rms ev %", "n0 sim", "n0 exp");
  // Undrained: "rms q/qp" is q only; its p′ path residual is in report.json (rms_p_over_Pc).
  auto test_row = [&](const LabTest& t, const EvalResult& e, const char* role) {
    const Residuals res = residuals(e, t, c);
    if (!e.ok) {
      s += line("%-26s FAILED: %s", (t.name + role).c_str(), e.error.c_str());
      return;
    }
    char n0e[16] = "-";
    if (std::isfinite(res.n0_exp)) std::snprintf(n0e, sizeof n0e, "%.4f", res.n0_exp);
    char ev[16] = "-";
    if (t.kind == "drained") std::snprintf(ev, sizeof ev, "%.3f", res.rms_eps_v_pct);
    char d0[16] = "-", dp[16] = "-";
    if (std::isfinite(res.phi_residual_error_deg)) std::snprintf(d0, sizeof d0, "%+.2f", res.phi_residual_error_deg);
    if (std::isfinite(res.phi_peak_error_deg)) std::snprintf(dp, sizeof dp, "%+.2f", res.phi_peak_error_deg);
    s += line("%-26s %9s %9s %10.3f %10s %8.4f %8s", (t.name + role).c_str(), d0, dp, res.rms_q_rel, ev, res.n0_sim, n0e);
  };
  test_row(c.calibration, r.calibration, " (calibration)");
  for (std::size_t k = 0; k < c.validations.size() && k < r.validation_runs.size(); ++k)
    test_row(c.validations[k], r.validation_runs[k], "");
  s += line("(dphi = simulated - experimental, degrees; rms q over the strain range relative to the experimental peak)");
  if (r.budget_exhausted) s += line("note: the evaluation budget ran out before every stage converged");
  return s;
}

Status write_report(const CalibrationConfig& c, const CalibrationResult& r, const Evaluator& e, const RunInfo& info) {
  const fs::path dir(c.output_dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Status::Error(ErrorCode::kIo, "cannot create " + dir.string() + ": " + ec.message());
  nlohmann::json j;
  j["config"] = nlohmann::json::parse(c.source_text);
  j["fitted"] = {{"eta_r", r.fitted.eta_r}, {"phi_c_deg", r.fitted.phi_c_deg}, {"density_knob", r.fitted.knob},
                 {"sigmaA_kPa", r.preparation.sigmaA_kPa}, {"phi_c_comp_deg", r.preparation.phi_c_comp_deg},
                 {"n0", r.calibration.n0}};
  auto num_or_null = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  j["uncertainty"] = {{"eta_r", num_or_null(r.uncertainty.eta_r)}, {"phi_c_deg", num_or_null(r.uncertainty.phi_c_deg)},
                      {"density_knob", num_or_null(r.uncertainty.knob)}, {"seeds", r.uncertainty.seeds},
                      {"spread_phi_residual_deg", r.uncertainty.phi_residual_deg},
                      {"spread_phi_peak_deg", r.uncertainty.phi_peak_deg}, {"spread_n0", r.uncertainty.n0},
                      {"method", "seed spread of the metric divided by its sensitivity (stage surrogates)"}};
  j["target_phi_residual_deg"] = r.target_phi_residual_deg;
  nlohmann::json ref = nlohmann::json::object();
  for (const auto& [k, v] : c.reference) ref[k] = v;
  if (!c.reference_source.empty()) ref["source"] = c.reference_source;
  j["reference"] = ref;
  j["residuals"]["calibration"] = residual_json(residuals(r.calibration, c.calibration, c));
  for (std::size_t k = 0; k < r.validation_runs.size(); ++k)
    j["residuals"][c.validations[k].name] = residual_json(residuals(r.validation_runs[k], c.validations[k], c));
  nlohmann::json evals = nlohmann::json::array();
  std::set<std::string> seen;
  for (const EvalResult& x : e.all()) {
    if (!seen.insert(x.key).second) continue;
    evals.push_back({{"key", x.key}, {"stage", x.stage}, {"test", x.test}, {"seed", x.seed},
                     {"params", {{"eta_r", x.params.eta_r}, {"density_knob", x.params.knob}, {"phi_c_deg", x.params.phi_c_deg}}},
                     {"ok", x.ok}, {"error", x.error}, {"n_after_compaction", x.n_after_compaction}, {"n0", x.n0},
                     {"phi_peak_deg", x.phi_peak_deg}, {"phi_residual_deg", num_or_null(x.phi_residual_deg)},
                     {"max_contraction_pct", x.max_contraction_pct}, {"wall_s", x.wall_s}, {"steps", x.steps}});
  }
  j["evaluations"] = evals;
  j["log"] = r.log;
  j["distinct_evaluations"] = r.distinct_evaluations;
  j["wall_time_s"] = info.wall_time_s;
  if (Status s = write_text(dir / "report.json", j.dump(2)); !s) return s;

  const std::string h5 = (dir / "report.h5").string(), tmp = h5 + ".tmp";
  fs::remove(tmp, ec);
  for (const EvalResult& x : e.all())
    if (x.ok)
      if (Status s = save_table(tmp, "/evaluations/" + x.key, curve_table(x), {{"stage", x.stage}, {"test", x.test}}); !s) return s;
  if (Status s = save_table(tmp, "/fitted/calibration", curve_table(r.calibration)); !s) return s;
  for (std::size_t k = 0; k < r.validation_runs.size(); ++k)
    if (r.validation_runs[k].ok)
      if (Status s = save_table(tmp, "/fitted/" + c.validations[k].name, curve_table(r.validation_runs[k])); !s) return s;
  fs::rename(tmp, h5, ec);
  if (ec) return Status::Error(ErrorCode::kIo, "cannot rename " + tmp);

  if (Status s = figure(c.calibration, r.calibration, dir / ("calibration_" + c.calibration.name + ".png")); !s) return s;
  for (std::size_t k = 0; k < r.validation_runs.size(); ++k)
    if (r.validation_runs[k].ok)
      if (Status s = figure(c.validations[k], r.validation_runs[k], dir / ("validation_" + c.validations[k].name + ".png")); !s)
        return s;
  return write_text(dir / "summary.txt", summary_text(c, r, info));
}

}  // namespace grainfit::calibrate
