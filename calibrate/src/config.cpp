#include "grainfit/calibrate/config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "grainfit/config/json_reader.hpp"
#include "grainfit/scene/scene.hpp"

namespace grainfit::calibrate {
namespace fs = std::filesystem;
using config::ObjectReader;
using config::Range;

namespace {


Bounds read_bounds(ObjectReader& r, std::string_view key, Bounds fallback, Range allowed) {
  if (!r.has(key)) return fallback;
  const auto v = r.interval(key, allowed);
  return {v[0], v[1]};
}

// Replicates averaged on a 0.1 % grid up to the strain every replicate reaches.
void average_replicates(LabTest& t) {
  double top = 1e300;
  for (const Curve& c : t.replicates) top = std::min(top, c.eps_a_pct.back());
  t.eps_a_max_pct = top;
  std::vector<double> grid;
  for (double e = 0; e <= top + 1e-9; e += 0.1) grid.push_back(e);
  auto mean_of = [&](auto member) {
    std::vector<double> sum(grid.size(), 0.0);
    std::vector<int> count(grid.size(), 0);
    for (const Curve& c : t.replicates) {
      const std::vector<double>& y = c.*member;
      if (y.empty()) continue;
      const std::vector<double> v = resample(c.eps_a_pct, y, grid);
      for (std::size_t k = 0; k < grid.size(); ++k)
        if (std::isfinite(v[k])) sum[k] += v[k], ++count[k];
    }
    std::vector<double> out(grid.size(), std::nan(""));
    bool any = false;
    for (std::size_t k = 0; k < grid.size(); ++k)
      if (count[k]) out[k] = sum[k] / count[k], any = true;
    return any ? out : std::vector<double>{};
  };
  t.q_kPa = mean_of(&Curve::q_kPa);
  t.eps_v_pct = mean_of(&Curve::eps_v_pct);
  t.p_kPa = mean_of(&Curve::p_kPa);
  t.eps_a_pct = grid;
}

LabTest read_test(ObjectReader& r, const fs::path& base) {
  LabTest t;
  std::vector<std::string> files;
  if (r.has("files")) files = r.string_list("files", 1);
  else files.push_back(r.string("file"));
  const std::string test_id = r.string_or("test_id", "");
  if (!r.ok()) return t;
  for (const std::string& f : files) {
    const fs::path p = fs::path(f).is_absolute() ? fs::path(f) : base / f;
    auto curve = load_curve(p.lexically_normal().string(), test_id);
    if (!curve.ok()) {
      r.fail(r.has("files") ? "files" : "file", "could not be loaded: " + curve.status().message());
      return t;
    }
    t.replicates.push_back(std::move(curve).value());
  }
  const Curve& first = t.replicates.front();
  t.kind = first.kind;
  t.name = test_id.empty() ? fs::path(first.file).stem().string() : test_id;
  double pc = 0, n0 = 0;
  int n0_count = 0;
  for (const Curve& c : t.replicates) {
    if (c.kind != t.kind) r.fail("files", "mixes drained and undrained replicates");
    if (std::abs(c.Pc_kPa - first.Pc_kPa) > 0.05 * first.Pc_kPa)
      r.fail("files", "replicates must share Pc within 5 % (" + std::to_string(c.Pc_kPa) + " vs " +
                          std::to_string(first.Pc_kPa) + " kPa)");
    // Averaging makes a 0.1 % grid up to the common strain: a strain far beyond 100 % (a curve in
    // other units) would allocate without bound.
    if (!(c.eps_a_pct.back() > 0 && c.eps_a_pct.back() <= 100))
      r.fail(r.has("files") ? "files" : "file",
             "holds a curve (" + c.file + ") whose axial strain ends at " + std::to_string(c.eps_a_pct.back()) +
                 " %; expected an end in (0, 100] % (eps_a_pct is a percentage)");
    pc += c.Pc_kPa;
    if (c.n0) n0 += *c.n0, ++n0_count;
  }
  if (!r.ok()) return t;
  t.Pc_kPa = pc / t.replicates.size();
  if (n0_count == static_cast<int>(t.replicates.size())) t.n0 = n0 / n0_count;
  average_replicates(t);
  return t;
}

}  // namespace

DensityKnob CalibrationConfig::knob() const {
  DensityKnob k;
  k.sigmaA_max_kPa = std::min(sigmaA_kPa.hi, collapse_ratio * calibration.Pc_kPa);
  k.phi_c_comp_min_deg = phi_c_comp_deg.lo;
  return k;
}

void apply_quick_preset(CalibrationConfig& c) {
  c.fidelity.n_particles = std::min<std::size_t>(c.fidelity.n_particles, 300);
  c.fidelity.inertia_number = std::max(c.fidelity.inertia_number, 1e-2);
  c.fidelity.uncertainty_seeds = 1;
  c.fidelity.compaction_strain_rate_per_s = 0;  // the fast default protocol: a slow one is 10× the steps
}

Result<CalibrationConfig> load_calibration_config(const std::string& path) {
  auto json = config::read_json_file(path);
  if (!json.ok()) return json.status();
  const nlohmann::json& doc = json.value();
  ObjectReader r(doc, path);
  CalibrationConfig c;
  c.file = path;
  c.source_text = doc.dump(2);
  const fs::path base = fs::path(path).parent_path();

  // Tests first: the sample may take its gradation from the calibration test's database file.
  {
    ObjectReader t = r.object("calibration_test");
    c.calibration = read_test(t, base);
  }
  for (ObjectReader& v : r.objects("validation_tests")) c.validations.push_back(read_test(v, base));
  {
    ObjectReader s = r.object("sample");
    if (s.boolean_or("gradation_from_calibration_test", false)) {
      SampleOptions so;
      so.n_particles = static_cast<std::size_t>(s.integer_or("n_particles", 2000, 2, 5'000'000));
      so.density_kg_m3 = s.number_or("density_kg_m3", 2650, Range::open(0, 1e5));
      so.seed = static_cast<std::uint64_t>(s.integer_or("seed", 1, 0, std::int64_t{1} << 62));
      so.truncate_fine_pct = s.number_or("truncate_fine_pct", 3, Range::closed_open(0, 45));
      so.truncate_coarse_pct = s.number_or("truncate_coarse_pct", 3, Range::closed_open(0, 45));
      so.length_scale = s.number_or("length_scale", 1, Range::open(0, 1e6));
      if (s.ok()) {
        const std::string& f = c.calibration.replicates.empty() ? "" : c.calibration.replicates.front().file;
        auto mat = load_stdb(f);
        if (!mat.ok() || mat.value().psd.size() < 2)
          s.fail("gradation_from_calibration_test", "needs a Sand Triaxial Test Database file with a gradation");
        else
          for (const auto& g : mat.value().psd) so.gradation.push_back({g.diameter_mm * 1e-3, g.finer_pct});
      }
      if (s.ok())
        if (Status st = so.validate(); !st) s.fail("gradation_from_calibration_test", st.message());
      c.sample = so;
    } else {
      c.sample = read_sample(s);
    }
  }
  {
    ObjectReader f = r.object("fixed");
    c.fixed.Ec_Pa = 1e3 * f.number("Ec_kPa", Range::open_closed(0, kMaxModulus_kPa));
    c.fixed.alpha_s = f.number("alpha_s", Range::closed(0, 1e3));
    c.fixed.alpha_r = f.number("alpha_r", Range::closed(0, 1e3));
    c.fixed.alpha_tw = f.number_or("alpha_tw", 0, Range::closed(0, 1e3));
    c.fixed.fragile_adhesion = f.boolean_or("fragile_adhesion", true);
  }
  {
    ObjectReader f = r.object("fit");
    c.eta_r = read_bounds(f, "eta_r", c.eta_r, Range::closed(0, 10));
    c.phi_c_deg = read_bounds(f, "phi_c_deg", c.phi_c_deg, Range::open(0, 90));
    c.sigmaA_kPa = read_bounds(f, "sigmaA_kPa", c.sigmaA_kPa, Range::closed(0, 1e6));
    c.phi_c_comp_deg = read_bounds(f, "phi_c_comp_deg", c.phi_c_comp_deg, Range::closed_open(0, 90));
    c.collapse_ratio = f.number_or("sigmaA_max_over_Pc", 1.25, Range::above(0));
  }
  if (auto res = r.optional_object("residuals")) {
    c.residual_from_pct = res->number_or("residual_from_pct", 25, Range::closed_open(0, 100));
    c.strain_range_pct = read_bounds(*res, "strain_range_pct", c.strain_range_pct, Range::closed(0, 100));
  }
  c.fidelity.n_particles = c.sample.n_particles;
  std::string n_key = "sample.n_particles";  // where the evaluations' particle number comes from
  if (auto f = r.optional_object("fidelity")) {
    if (f->has("n_particles")) n_key = "fidelity.n_particles";
    c.fidelity.n_particles =
        static_cast<std::size_t>(f->integer_or("n_particles", static_cast<std::int64_t>(c.sample.n_particles), 50, 5'000'000));
    c.fidelity.inertia_number = f->number_or("inertia_number", 1e-3, Range::open_closed(0, 0.1));
    c.fidelity.dt_safety = f->number_or("dt_safety", 0.8, Range::open_closed(0, 1));
    c.fidelity.uncertainty_seeds = static_cast<int>(f->integer_or("uncertainty_seeds", 2, 0, 20));
    if (auto rate = f->optional_number("compaction_strain_rate_per_s", Range::open_closed(0, 100)))
      c.fidelity.compaction_strain_rate_per_s = *rate;
  }
  if (auto o = r.optional_object("optimiser")) {
    c.optimiser.max_evaluations = static_cast<int>(o->integer_or("max_evaluations", 30, 4, 10000));
    c.optimiser.phi0_tolerance_deg = o->number_or("phi0_tolerance_deg", 0.5, Range::above(0));
    c.optimiser.knob_tolerance = o->number_or("knob_tolerance", 0.05, Range::above(0));
    c.optimiser.phi_c_tolerance_deg = o->number_or("phi_c_tolerance_deg", 1.0, Range::above(0));
    c.optimiser.iterations = static_cast<int>(o->integer_or("iterations", 2, 1, 20));
    c.optimiser.parallel = static_cast<int>(o->integer_or("parallel", 2, 1, 256));
  }
  if (auto ref = r.optional_object("reference")) {
    for (const char* k : {"eta_r", "phi_c_deg", "sigmaA_kPa", "phi_c_comp_deg", "n0"})
      if (auto v = ref->optional_number(k, Range::any())) c.reference.emplace_back(k, *v);
    c.reference_source = ref->string("source");
  }
  {
    const std::string out = r.string_or("output", "out");
    c.output_dir = (fs::path(out).is_absolute() ? fs::path(out) : base / out).lexically_normal().string();
    if (r.ok())
      if (const std::string problem = output_folder_problem(c.output_dir); !problem.empty()) r.fail("output", problem);
  }
  if (Status st = r.finish(); !st) return st;
  // Cross-field rules.
  auto bad = [&](const std::string& key, const std::string& what) {
    return Status::Invalid(path + ": key '" + key + "' " + what);
  };
  if (c.calibration.kind != "drained") return bad("calibration_test", "must be a drained test (§4.1 uses φ0 and εv)");
  if (c.calibration.eps_v_pct.empty()) return bad("calibration_test", "needs eps_v_pct for the volumetric response");
  const double top = c.calibration.eps_a_max_pct;
  if (c.residual_from_pct >= top)
    return bad("residuals.residual_from_pct", "= " + std::to_string(c.residual_from_pct) +
                                                  " must be below the calibration test's largest strain " +
                                                  std::to_string(top) + " %");
  if (c.strain_range_pct.hi > top + 1e-9) c.strain_range_pct.hi = top;
  if (c.phi_c_comp_deg.lo >= c.phi_c_deg.lo)
    return bad("fit.phi_c_comp_deg", "lower bound must be below the lower bound of phi_c_deg");
  // A cell too small for the sample would fail every DEM evaluation, after the output folder has
  // been made. The same estimate as load_scene's for dem: the cell at solid fraction 0.7 against
  // the minimum the neighbour list needs.
  {
    SampleOptions so = c.sample;
    so.n_particles = c.fidelity.n_particles;
    if (const std::string problem = cell_size_problem(so, SimulationOptions{}.skin_per_diameter); !problem.empty())
      return bad(n_key, problem);
  }
  return c;
}

}  // namespace grainfit::calibrate
