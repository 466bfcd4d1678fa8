#include "grainfit/calibrate/number_text.hpp"
#include "grainfit/calibrate/report.hpp"


#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "grainfit/build_info.hpp"
#include "grainfit/calibrate/strain_measure.hpp"
#include "grainfit/hdf5/hdf5_io.hpp"
#include "grainfit/plot/png_plot.hpp"
#include "grainfit/fnv1a.hpp"
#include "grainfit/scene/atomic_file.hpp"

namespace grainfit::calibrate {
namespace fs = std::filesystem;

namespace {

nlohmann::json num_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json residual_json(const Residuals& r) {
  return {{"phi_peak_error_deg", num_or_null(r.phi_peak_error_deg)},
          {"phi_residual_error_deg", num_or_null(r.phi_residual_error_deg)},
          {"rms_q_over_q_peak", num_or_null(r.rms_q_rel)}, {"rms_eps_v_pct", num_or_null(r.rms_eps_v_pct)},
          {"rms_p_over_Pc", num_or_null(r.rms_p_rel)}, {"n0_sim", num_or_null(r.n0_sim)},
          {"n0_exp", num_or_null(r.n0_exp)}, {"objective", num_or_null(r.objective)}};
}

std::string line(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string line(const char* fmt, ...) {
  char b[1024];
  va_list a;
  va_start(a, fmt);
  std::vsnprintf(b, sizeof b, fmt, a);
  va_end(a);
  return std::string(b) + "\n";
}

// A table cell: "-" for a value that is not there.
std::string cell_text(const char* format, double v) { return number_text(v, format, "-"); }

std::optional<double> reference_of(const CalibrationConfig& c, const std::string& key) {
  for (const auto& [k, v] : c.reference)
    if (k == key) return v;
  return std::nullopt;
}

// Who made a curve, for the legend: a YADE run says so in its metadata (the Table 2 twin's
// "# test: ... (YADE 2023.02a reference run ...)"), so does a grainfit run (dem's curves.csv:
// "source: grainfit dem run"); anything else is a laboratory test.
std::string source_word(const Curve& c) {
  for (const auto& [k, v] : c.metadata)
    if (v.find("YADE") != std::string::npos) return "YADE";
  for (const auto& [k, v] : c.metadata)
    if (v.find("grainfit") != std::string::npos) return "grainfit";
  return "lab";
}

// The two panels of one test: q–εa, and εv–εa (drained) or q–p′ (undrained); data dashed, DEM solid.
std::pair<plot::Panel, plot::Panel> test_panels(const LabTest& t, const EvalResult& sim, bool compact_title) {
  using namespace plot;
  const bool drained = t.drained();
  const std::string eps = std::string("εa [%, ") + std::string(measure_name(t.strain_measure)) + "]";
  const std::string tag = t.name + (t.calibration() ? " (cal.)" : " (val.)") + ", " +
                          std::to_string(static_cast<int>(std::lround(t.Pc_kPa))) + " kPa";
  Panel q{.title = compact_title ? tag : "Deviator stress", .x_label = eps, .y_label = "q [kPa]"};
  Panel second{.title = compact_title ? tag : (drained ? "Volumetric strain (contraction +)" : "Effective stress path"),
               .x_label = drained ? eps : "p′ [kPa]", .y_label = drained ? "εv [%]" : "q [kPa]"};
  int colour = 1;
  for (const Curve& c : t.replicates) {
    Series s{.label = source_word(c) + " " + (c.test_id.empty() ? fs::path(c.file).stem().string() : c.test_id),
             .x = c.eps_a_pct, .y = c.q_kPa, .color = palette(colour)};
    s.dashed = true;
    q.series.push_back(s);
    Series s2 = s;
    if (drained) s2.y = c.eps_v_pct;
    else s2.x = c.p_kPa;
    second.series.push_back(s2);
    ++colour;
  }
  if (sim.ok) {
    const SimCurve sc = in_test_measure(sim, t);
    Series dq{.label = "DEM", .x = sc.eps_a_pct, .y = sc.q_kPa, .color = palette(0)};
    q.series.push_back(dq);
    Series d2 = dq;
    if (drained) d2.y = sc.eps_v_pct;
    else d2.x = sc.p_kPa;
    second.series.push_back(d2);
  }
  return {q, second};
}

Status figure(const LabTest& t, const EvalResult& sim, const fs::path& path) {
  plot::Figure fig;
  fig.width_px = 1500;
  fig.height_px = 560;
  fig.columns = 2;
  fig.title = t.name + " (" + t.kind + ", Pc = " + std::to_string(static_cast<int>(std::lround(t.Pc_kPa))) +
              " kPa): data (dashed) vs calibrated DEM";
  auto [a, b] = test_panels(t, sim, false);
  fig.panels = {a, b};
  return plot::write_png(fig, path.string());
}

// Every test in one grid: three tests a row, each as its two panels.
Status grid_figure(const CalibrationConfig& c, const CalibrationResult& r, const fs::path& path) {
  plot::Figure fig;
  const int per_row = c.tests.size() >= 3 ? 3 : static_cast<int>(c.tests.size());
  fig.columns = 2 * per_row;
  const int rows = static_cast<int>((c.tests.size() + per_row - 1) / per_row);
  fig.width_px = 700 * per_row;
  fig.height_px = 60 + 380 * rows;
  fig.font_scale = 1;
  fig.title = "All tests: data dashed, calibrated DEM solid (cal. = calibration, val. = validation)";
  for (std::size_t t = 0; t < c.tests.size(); ++t) {
    auto [a, b] = test_panels(c.tests[t], r.final_runs[t], true);
    a.legend = b.legend = t == 0;
    fig.panels.push_back(a);
    fig.panels.push_back(b);
  }
  return plot::write_png(fig, path.string());
}

Table curve_table(const EvalResult& r) {
  Table t;
  t.names = {"eps_a_pct", "q_kPa", "eps_v_pct", "p_kPa"};
  t.units = {"% (log)", "kPa", "% (log)", "kPa"};
  t.columns = {r.eps_a_pct, r.q_kPa, r.eps_v_pct, r.p_kPa};
  return t;
}

double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Medians of |Δφp| and RMS q/q_peak over a set of tests.
struct Medians {
  double rms_q = std::nan(""), abs_dphi_p = std::nan(""), abs_dphi_0 = std::nan("");
  int tests = 0;
};
Medians medians_of(const CalibrationConfig& c, const CalibrationResult& r, const std::vector<std::size_t>& tests) {
  std::vector<double> q, dp, d0;
  for (std::size_t t : tests) {
    const Residuals res = residuals(r.final_runs[t], c.tests[t], c);
    if (!r.final_runs[t].ok) continue;
    q.push_back(res.rms_q_rel);
    dp.push_back(std::abs(res.phi_peak_error_deg));
    d0.push_back(std::abs(res.phi_residual_error_deg));
  }
  return {median(q), median(dp), median(d0), static_cast<int>(q.size())};
}

// FNV-1a of a file's bytes, as 16 hex digits ("" when it cannot be read): enough to tell whether
// a report was made from the files at hand.
std::string file_hash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  std::uint64_t h = kFnv1aOffset;
  char buf[65536];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    h = fnv1a(buf, static_cast<std::size_t>(in.gcount()), h);
    if (!in) break;
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

nlohmann::json provenance(const CalibrationConfig& c) {
  const BuildInfo b = build_info();
  nlohmann::json files = nlohmann::json::array();
  std::set<std::string> seen;
  for (const LabTest& t : c.tests)
    for (const Curve& r : t.replicates)
      if (seen.insert(r.file).second) files.push_back({{"file", r.file}, {"fnv1a", file_hash(r.file)}});
  return {{"grainfit_version", b.version}, {"grainfit_commit", b.commit}, {"build_type", b.build_type},
          {"compiler", b.compiler}, {"build_flags", b.flags},
          {"config", {{"file", c.file}, {"fnv1a", file_hash(c.file)}}}, {"curve_files", files}};
}

std::vector<std::size_t> all_tests(const CalibrationConfig& c) {
  std::vector<std::size_t> v(c.tests.size());
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = k;
  return v;
}

// Size check: φp and φ0 at the larger N minus their means over the default-N seeds.
struct SizeBias {
  std::string test;
  double dphi_p = std::nan(""), dphi_0 = std::nan("");
};
std::vector<SizeBias> size_biases(const CalibrationConfig& c, const CalibrationResult& r) {
  std::vector<SizeBias> out;
  const auto cal = c.calibration_tests();
  for (std::size_t k = 0; k < r.size_runs.size() && k < cal.size(); ++k) {
    const std::size_t t = cal[k];
    if (!r.size_runs[k].ok) continue;
    std::vector<double> fp, f0;
    auto add = [&](const EvalResult& e) {
      if (!e.ok) return;
      const SimMetrics m = sim_metrics(e, c.tests[t], c);
      fp.push_back(m.phi_peak_deg);
      f0.push_back(m.phi_residual_deg);
    };
    add(r.final_runs[t]);
    for (const EvalResult& e : r.seed_runs[t]) add(e);
    const SimMetrics big = sim_metrics(r.size_runs[k], c.tests[t], c);
    double mp = 0, m0 = 0;
    for (double v : fp) mp += v / fp.size();
    for (double v : f0) m0 += v / f0.size();
    out.push_back({c.tests[t].name, big.phi_peak_deg - mp, big.phi_residual_deg - m0});
  }
  return out;
}

// What check_plausible found unusual in the curves (each message names its file and column).
std::vector<std::string> curve_warnings(const CalibrationConfig& c) {
  std::vector<std::string> w;
  for (const LabTest& t : c.tests)
    for (const Curve& curve : t.replicates) w.insert(w.end(), curve.warnings.begin(), curve.warnings.end());
  return w;
}

}  // namespace

std::string summary_text(const CalibrationConfig& c, const CalibrationResult& r, const RunInfo& info) {
  std::string s;
  s += line("\ngrainfit calibrate: %s%s", c.file.c_str(), info.quick ? "  (quick preset)" : "");
  s += line("%d distinct DEM evaluations and %d preparation-only runs (%d run now, %d from the cache), %.0f s wall",
            r.distinct_evaluations, r.preparation_only_evaluations, info.new_evaluations, info.cached_evaluations,
            info.wall_time_s);
  if (info.reused_preparations > 0)
    s += line("%d of the runs made now started from a sample prepared for an earlier run (same preparation)",
              info.reused_preparations);
  s += line("%zu tests in %zu density groups; density measure: %s", c.tests.size(), c.groups.size(),
            density_measure_name(c.density_measure));
  for (const std::string& w : curve_warnings(c)) s += line("warning: %s", w.c_str());
  s += line("\n%-22s %-20s %-10s %s", "parameter", "value ± 1 sd", "reference", "determined by these tests?");
  for (const ParameterAssessment& a : r.parameters) {
    std::string v = a.name.rfind("knob", 0) == 0 ? cell_text("%+.3f", a.value) : cell_text("%.3f", a.value);
    if (a.determined && std::isfinite(a.sigma)) v += " ± " + cell_text("%.3f", a.sigma);
    const auto ref = reference_of(c, a.name);
    std::string verdict = a.determined ? "yes" : "NO";
    for (const std::string& f : a.flags) verdict += "; " + f;
    s += line("%-22s %-20s %-10s %s", a.name.c_str(), v.c_str(), ref ? cell_text("%.3f", *ref).c_str() : "", verdict.c_str());
    if (!a.determined || !a.flags.empty()) s += line("%-22s   %s", "", a.note.c_str());
  }
  s += line("%-22s Ec = %g kPa, alpha_s = %g, alpha_r = %g", "fixed", c.fixed.Ec_Pa / 1e3, c.fixed.alpha_s, c.fixed.alpha_r);
  if (!c.reference_source.empty()) s += line("reference: %s", c.reference_source.c_str());
  s += line("intervals: ±1 sd from the seed noise of one run (%d degrees of freedom: phi_0 %.2f deg, phi_p %.2f deg, "
            "n0 %.4f, misfit %.3f) through the local sensitivity",
            r.noise.dof, r.noise.phi_residual_deg, r.noise.phi_peak_deg, r.noise.n0, r.noise.objective);

  s += line("\n%-10s %-14s %-10s %-9s %-12s %-8s %-8s %-10s %s", "group", "preparation", "sigmaA kPa", "phi_c,comp",
            "n0 reachable", "n0 aim", "n0 run", "Dr model", "Dr lab");
  for (std::size_t g = 0; g < c.groups.size(); ++g) {
    const GroupFit& gf = r.groups[g];
    const std::string reach = cell_text("%.3f", gf.reachable.n_min) + "-" + cell_text("%.3f", gf.reachable.n_max);
    s += line("%-10s %-14s %-10s %-9s %-12s %-8s %-8s %-10s %s", gf.name.c_str(),
              gf.fitted ? "fitted" : gf.from_density ? "from its n0" : "from density", cell_text("%.1f", gf.preparation.sigmaA_kPa).c_str(),
              cell_text("%.2f", gf.preparation.phi_c_comp_deg).c_str(), reach.c_str(), cell_text("%.4f", gf.n0_target).c_str(),
              cell_text("%.4f", gf.n0_fitted).c_str(),
              cell_text("%.0f %%", model_relative_density_pct(gf.reachable, gf.n0_fitted)).c_str(),
              c.groups[g].Dr_pct ? cell_text("%.0f %%", *c.groups[g].Dr_pct).c_str() : "-");
    if (gf.reachable.collapse)
      s += line("%-10s collapse at the release beyond sigma_A %.0f kPa (n0 %.4f at the largest sigma_A scanned)", "",
                gf.reachable.sigmaA_at_n_max_kPa, gf.reachable.n_at_largest_sigmaA);
    if (!gf.reach_problem.empty()) s += line("%-10s %s", "", gf.reach_problem.c_str());
    if (std::isfinite(gf.dk_dphi_c))
      s += line("%-10s correlation with phi_c: holding n0, dk/dphi_c = %+.3f per deg; at fixed k, dn0/dphi_c = %s per deg",
                "", gf.dk_dphi_c, cell_text("%+.4f", gf.dn0_dphi_c).c_str());
  }
  if (std::isfinite(r.dphi0_dphi_c)) s += line("phi_0 against phi_c over stage 3's runs: %+.3f deg per deg", r.dphi0_dphi_c);

  s += line("\n%-8s %-8s %-4s %6s %8s %8s %9s %9s %8s %8s", "test", "group", "role", "Pc", "dphi_0", "dphi_p",
            "rms q/qp", "rms ev %", "n0 sim", "n0 exp");
  for (std::size_t t = 0; t < c.tests.size(); ++t) {
    const LabTest& lt = c.tests[t];
    const EvalResult& e = r.final_runs[t];
    const char* role = lt.calibration() ? "cal" : "val";
    if (!e.ok) {
      s += line("%-8s %-8s %-4s FAILED: %s", lt.name.c_str(), c.groups[lt.group].name.c_str(), role, e.error.c_str());
      continue;
    }
    const Residuals res = residuals(e, lt, c);
    s += line("%-8s %-8s %-4s %6.0f %8s %8s %9.3f %9s %8.4f %8s", lt.name.c_str(), c.groups[lt.group].name.c_str(), role,
              lt.Pc_kPa, cell_text("%+.2f", res.phi_residual_error_deg).c_str(), cell_text("%+.2f", res.phi_peak_error_deg).c_str(),
              res.rms_q_rel, lt.drained() ? cell_text("%.3f", res.rms_eps_v_pct).c_str() : "-", res.n0_sim,
              cell_text("%.4f", res.n0_exp).c_str());
  }
  s += line("(dphi = simulated - data, degrees, in each file's strain measure; rms q over the strain range relative to the data's peak)");
  s += line("\n%-16s %6s %12s %12s %12s", "medians", "tests", "rms q/qp", "|dphi_p|", "|dphi_0|");
  auto med_row = [&](const std::string& name, const std::vector<std::size_t>& ts) {
    const Medians m = medians_of(c, r, ts);
    s += line("%-16s %6d %12s %12s %12s", name.c_str(), m.tests, cell_text("%.3f", m.rms_q).c_str(),
              cell_text("%.2f", m.abs_dphi_p).c_str(), cell_text("%.2f", m.abs_dphi_0).c_str());
  };
  med_row("all tests", all_tests(c));
  med_row("calibration", c.calibration_tests());
  med_row("validation", c.validation_tests());
  for (const DensityGroup& g : c.groups) med_row("group " + g.name, g.tests);
  const auto bias = size_biases(c, r);
  if (!bias.empty()) {
    s += line("\nsize check at N = %zu (minus the N = %zu seed mean):", c.fidelity.size_check_n_particles,
              c.fidelity.n_particles);
    for (const SizeBias& b : bias)
      s += line("  %-10s dphi_p %s deg, dphi_0 %s deg", b.test.c_str(), cell_text("%+.2f", b.dphi_p).c_str(),
                cell_text("%+.2f", b.dphi_0).c_str());
  }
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
  j["provenance"] = provenance(c);
  j["density_measure"] = density_measure_name(c.density_measure);
  nlohmann::json groups = nlohmann::json::object();
  for (std::size_t g = 0; g < c.groups.size(); ++g) {
    const GroupFit& gf = r.groups[g];
    groups[gf.name] = {{"preparation_kind", preparation_name(c.groups[g].preparation)},
                       {"fitted", gf.fitted},
                       {"from_density", gf.from_density},
                       {"density_knob", gf.k},
                       {"knob_range", {gf.knob.lo, gf.knob.hi}},
                       {"sigmaA_max_kPa", gf.knob.sigmaA_max_kPa},
                       {"sigmaA_kPa", gf.preparation.sigmaA_kPa},
                       {"phi_c_comp_deg", gf.preparation.phi_c_comp_deg},
                       {"reference_Pc_kPa", c.groups[g].reference_Pc_kPa},
                       {"n0_target", num_or_null(gf.n0_target)},
                       {"n0", num_or_null(gf.n0_fitted)},
                       {"Dr_lab_pct", c.groups[g].Dr_pct ? nlohmann::json(*c.groups[g].Dr_pct) : nlohmann::json()},
                       {"Dr_model_pct", num_or_null(model_relative_density_pct(gf.reachable, gf.n0_fitted))},
                       {"reachable", {{"Pc_kPa", gf.reachable.Pc_kPa}, {"n0_min", num_or_null(gf.reachable.n_min)},
                                      {"n0_max", num_or_null(gf.reachable.n_max)},
                                      {"sigmaA_at_n0_max_kPa", gf.reachable.sigmaA_at_n_max_kPa},
                                      {"collapse", gf.reachable.collapse},
                                      {"n0_at_largest_sigmaA", num_or_null(gf.reachable.n_at_largest_sigmaA)}}},
                       {"reach_problem", gf.reach_problem},
                       {"dk_dphi_c_per_deg", num_or_null(gf.dk_dphi_c)},
                       {"dn0_dphi_c_per_deg", num_or_null(gf.dn0_dphi_c)}};
    nlohmann::json pts = nlohmann::json::array();
    for (const ReachablePoint& p : gf.reachable.points)
      pts.push_back({{"sigmaA_kPa", p.sigmaA_kPa}, {"phi_c_comp_deg", p.phi_c_comp_deg}, {"n0", p.n0}, {"ok", p.ok}});
    groups[gf.name]["reachable"]["points"] = pts;
  }
  j["fitted"] = {{"eta_r", r.eta_r}, {"phi_c_deg", r.phi_c_deg}, {"groups", groups}};
  nlohmann::json params = nlohmann::json::array();
  for (const ParameterAssessment& a : r.parameters)
    params.push_back({{"name", a.name}, {"value", num_or_null(a.value)}, {"sd", num_or_null(a.sigma)},
                      {"bounds", {a.lo, a.hi}}, {"sensitivity", num_or_null(a.sensitivity)},
                      {"sensitivity_unit", a.sensitivity_unit}, {"noise", num_or_null(a.noise)},
                      {"noise_unit", a.noise_unit}, {"determined", a.determined}, {"flags", a.flags}, {"note", a.note}});
  j["identifiability"] = {
      {"parameters", params},
      {"interval_meaning", "±1 standard deviation: the seed noise of one DEM run (sample seeds replicated, pooled over "
                           "tests) divided by the local sensitivity of the metric that sets the parameter"},
      {"noise", {{"phi_residual_deg", num_or_null(r.noise.phi_residual_deg)}, {"phi_peak_deg", num_or_null(r.noise.phi_peak_deg)},
                 {"n0", num_or_null(r.noise.n0)}, {"objective", num_or_null(r.noise.objective)}, {"dof", r.noise.dof}}},
      {"dphi0_dphi_c", num_or_null(r.dphi0_dphi_c)}};
  nlohmann::json windows = nlohmann::json::array();
  for (const SteadyWindow& w : r.windows)
    windows.push_back({{"test", c.tests[w.test].name}, {"phi_residual_deg", w.phi_residual_deg},
                       {"phi_change_deg", w.phi_change_deg}, {"dilatancy", w.dilatancy}, {"steady", w.steady},
                       {"used_for_eta_r", w.used}});
  j["stage1"] = {{"windows", windows}, {"target_phi_residual_deg", r.target_phi_residual_deg},
                 {"unsteady_uncertainty_deg", r.unsteady_phi_uncertainty_deg},
                 {"steady_rule", "phi moves < optimiser.steady_phi_change_deg across the window and |deps_v/deps_a| < "
                                 "optimiser.steady_dilatancy"}};
  nlohmann::json ref = nlohmann::json::object();
  for (const auto& [k, v] : c.reference) ref[k] = v;
  if (!c.reference_source.empty()) ref["source"] = c.reference_source;
  j["reference"] = ref;
  nlohmann::json tests = nlohmann::json::array();
  for (std::size_t t = 0; t < c.tests.size(); ++t) {
    const LabTest& lt = c.tests[t];
    nlohmann::json row = residual_json(residuals(r.final_runs[t], lt, c));
    row["test"] = lt.name;
    row["group"] = c.groups[lt.group].name;
    row["role"] = lt.calibration() ? "calibration" : "validation";
    row["Pc_kPa"] = lt.Pc_kPa;
    row["kind"] = lt.kind;
    row["strain_measure"] = std::string(measure_name(lt.strain_measure));
    row["ok"] = r.final_runs[t].ok;
    row["error"] = r.final_runs[t].error;
    tests.push_back(row);
  }
  j["tests"] = tests;
  nlohmann::json med = nlohmann::json::object();
  auto med_json = [&](const std::vector<std::size_t>& ts) {
    const Medians m = medians_of(c, r, ts);
    return nlohmann::json{{"tests", m.tests}, {"median_rms_q_over_q_peak", num_or_null(m.rms_q)},
                          {"median_abs_phi_peak_error_deg", num_or_null(m.abs_dphi_p)},
                          {"median_abs_phi_residual_error_deg", num_or_null(m.abs_dphi_0)}};
  };
  med["all"] = med_json(all_tests(c));
  med["calibration"] = med_json(c.calibration_tests());
  med["validation"] = med_json(c.validation_tests());
  for (const DensityGroup& g : c.groups) med["group " + g.name] = med_json(g.tests);
  j["medians"] = med;
  nlohmann::json size = nlohmann::json::array();
  for (const SizeBias& b : size_biases(c, r))
    size.push_back({{"test", b.test}, {"dphi_peak_deg", num_or_null(b.dphi_p)}, {"dphi_residual_deg", num_or_null(b.dphi_0)}});
  if (c.fidelity.size_check_n_particles > 0)
    j["size_check"] = {{"n_particles", c.fidelity.size_check_n_particles}, {"reference_n_particles", c.fidelity.n_particles},
                       {"bias", size}};
  nlohmann::json evals = nlohmann::json::array();
  std::set<std::string> seen;
  for (const EvalResult& x : e.all()) {
    if (!seen.insert(x.key).second) continue;
    evals.push_back({{"key", x.key}, {"stage", x.stage}, {"test", x.test}, {"group", x.group}, {"seed", x.seed},
                     {"prepare_only", x.prepare_only},
                     {"params", {{"eta_r", x.params.eta_r}, {"density_knob", x.params.knob}, {"phi_c_deg", x.params.phi_c_deg}}},
                     {"ok", x.ok}, {"error", x.error}, {"n_after_compaction", x.n_after_compaction}, {"n0", x.n0},
                     {"phi_peak_deg", x.phi_peak_deg}, {"phi_residual_deg", num_or_null(x.phi_residual_deg)},
                     {"max_contraction_pct", x.max_contraction_pct}, {"wall_s", x.wall_s}, {"steps", x.steps}});
  }
  j["evaluations"] = evals;
  j["log"] = r.log;
  j["warnings"] = curve_warnings(c);
  j["distinct_evaluations"] = r.distinct_evaluations;
  j["preparation_only_evaluations"] = r.preparation_only_evaluations;
  j["wall_time_s"] = info.wall_time_s;
  if (Status s = write_file_atomically(dir / "report.json", j.dump(2)); !s) return s;

  // report.h5 is assembled in a temporary and published by one rename (a failure leaves none).
  const fs::path h5 = dir / "report.h5";
  TemporaryFile temporary{temporary_name(h5)};
  const std::string& tmp = temporary.path;
  seen.clear();
  for (const EvalResult& x : e.all())
    if (x.ok && !x.prepare_only && seen.insert(x.key).second)
      if (Status s = save_table(tmp, "/evaluations/" + x.key, curve_table(x), {{"stage", x.stage}, {"test", x.test}}); !s) return s;
  for (std::size_t t = 0; t < c.tests.size(); ++t)
    if (r.final_runs[t].ok)
      if (Status s = save_table(tmp, "/fitted/" + c.tests[t].name, curve_table(r.final_runs[t])); !s) return s;
  if (Status s = publish(temporary, h5); !s) return s;

  for (std::size_t t = 0; t < c.tests.size(); ++t)
    if (r.final_runs[t].ok)
      if (Status s = figure(c.tests[t], r.final_runs[t],
                            dir / ((c.tests[t].calibration() ? "calibration_" : "validation_") + c.tests[t].name + ".png"));
          !s)
        return s;
  if (Status s = grid_figure(c, r, dir / "tests.png"); !s) return s;
  return write_file_atomically(dir / "summary.txt", summary_text(c, r, info));
}

}  // namespace grainfit::calibrate
